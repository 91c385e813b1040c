// Saving a file from the page: the browser's download of `text` as `name`.

/// Offers `text` (of MIME `type`) as a download called `name`.
export function download(name, text, type) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  a.click();
  URL.revokeObjectURL(a.href);
}
