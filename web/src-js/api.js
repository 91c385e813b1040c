// The classroom server's API from the browser (docs/API.md): JSON in and out, the session token as a bearer
// token, and the server's own error message (in plain words) when something is refused.

/// Calls `method path` with `token` and a JSON `body`; the answer's JSON, or an Error with the server's message.
export async function api(method, path, { token, body } = {}) {
  const headers = {};
  if (token) headers.Authorization = `Bearer ${token}`;
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  const response = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const type = response.headers.get('content-type') ?? '';
  const answer = type.includes('json') ? await response.json() : await response.text();
  if (!response.ok) {
    const error = new Error(answer?.error ?? `${response.status} ${response.statusText}`);
    error.status = response.status;
    error.code = answer?.code;
    error.params = answer?.params;
    throw error;
  }
  return answer;
}

/// A refusal in the page's language: the server's `code` translated by `t` (key `api.CODE`, with the values the
/// server sent; a `field` is translated too, key `api.field_NAME`), or its English sentence when there is no
/// translation (or for anything that is not a server error).
export function explainError(err, t) {
  if (!err?.code) return String(err?.message ?? err);
  const params = { ...(err.params ?? {}) };
  if (params.field && t(`api.field_${params.field}`) !== `api.field_${params.field}`) params.field = t(`api.field_${params.field}`);
  const text = t(`api.${err.code}`, params);
  return text === `api.${err.code}` ? err.message : text;
}

/// Whether the page was served by a classroom server (`arena serve`), which answers `/api/health`.
export async function classroomServer() {
  try {
    return (await api('GET', '/api/health')).status === 'ok';
  } catch {
    return false;
  }
}
