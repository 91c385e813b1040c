//! Logging in and out, and who am I.

use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::IntoResponse;
use serde::Deserialize;
use serde_json::{Value, json};

use super::body::Body;
use super::{ApiError, AppState};
use crate::auth::{COOKIE, Caller, SESSION_MS, random_hex, request_token, token_hash, verify_password};
use crate::store::now_ms;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Login {
    name: String,
    password: String,
}

/// A new session for `(teacher, student)`: the token, its CSRF token, and the cookie that carries it.
pub async fn new_session(
    state: &AppState,
    owner: (Option<i64>, Option<i64>),
) -> Result<(String, String, HeaderValue), ApiError> {
    let token = random_hex(32);
    let csrf = random_hex(16);
    state.store.create_session(&token_hash(&token), owner, &csrf, now_ms() + SESSION_MS).await?;
    let cookie = format!("{COOKIE}={token}; HttpOnly; SameSite=Strict; Path=/; Max-Age={}", SESSION_MS / 1000);
    let cookie = HeaderValue::from_str(&cookie).map_err(|_| ApiError::internal())?;
    Ok((token, csrf, cookie))
}

/// `POST /api/teachers/login`.
pub async fn login(State(state): State<AppState>, Body(login): Body<Login>) -> Result<impl IntoResponse, ApiError> {
    let teacher = state.store.teacher_by_name(login.name.trim()).await?;
    // Verify against a real hash even for an unknown name (one made once, with the same parameters), so the answer
    // takes as long either way and names cannot be found by timing.
    let known_hash = teacher.as_ref().map(|t| t.password_hash.clone());
    let password = login.password;
    // A few checks at a time: each takes ≈ 19 MiB, and a crowd of wrong logins must not take the server's memory.
    let turn = tokio::time::timeout(crate::limits::PASSWORD_CHECK_WAIT, state.limits.hashing.clone().acquire_owned())
        .await
        .map_err(|_| ApiError::busy("the server is checking many passwords at once: try again in a few seconds"))?
        .map_err(|_| ApiError::internal())?;
    let matches = tokio::task::spawn_blocking(move || {
        let _turn = turn;
        let hash = known_hash.unwrap_or_else(|| crate::auth::stand_in_hash().to_owned());
        verify_password(&password, &hash)
    })
    .await
    .map_err(|_| ApiError::internal())?;
    let Some(teacher) = teacher.filter(|_| matches) else {
        return Err(ApiError::unauthorized("wrong name or password"));
    };
    let (token, csrf, cookie) = new_session(&state, (Some(teacher.id), None)).await?;
    let mut headers = HeaderMap::new();
    headers.insert(header::SET_COOKIE, cookie);
    Ok((headers, Json(json!({ "token": token, "csrf": csrf, "teacher": { "id": teacher.id, "name": teacher.name } }))))
}

/// `POST /api/logout`: ends the caller's session.
pub async fn logout(
    State(state): State<AppState>,
    _caller: Caller,
    headers: HeaderMap,
) -> Result<impl IntoResponse, ApiError> {
    if let Some((token, _)) = request_token(&headers) {
        state.store.delete_session(&token_hash(&token)).await?;
    }
    let mut headers = HeaderMap::new();
    headers.insert(
        header::SET_COOKIE,
        HeaderValue::from_static("arena_session=; HttpOnly; SameSite=Strict; Path=/; Max-Age=0"),
    );
    Ok((headers, Json(json!({ "ok": true }))))
}

/// `GET /api/me`.
pub async fn me(caller: Caller) -> Json<Value> {
    Json(match caller {
        Caller::Teacher(t) => json!({ "role": "teacher", "id": t.id, "name": t.name }),
        Caller::Student(s) => json!({ "role": "student", "id": s.id, "nickname": s.nickname, "class_id": s.class_id }),
    })
}
