//! Who is calling: teachers log in with a name and a password (argon2 hashes), students join a class with its code
//! and a nickname; both get a session token. The browser keeps a teacher's token in an `HttpOnly` cookie, and a
//! change made with that cookie must carry the session's CSRF token in `X-CSRF-Token`; API clients (and students'
//! pages) send `Authorization: Bearer TOKEN`, which a browser never adds by itself, so it needs no CSRF token; a GET
//! may carry it as `?access_token=TOKEN` instead on the event streams only (live standings, a grade awaited: an EventSource
//! cannot set headers).

use argon2::Argon2;
use argon2::password_hash::phc::PasswordHash;
use argon2::password_hash::{PasswordHasher as _, PasswordVerifier as _};
use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use axum::http::{HeaderMap, Method, header};
use sha2::{Digest as _, Sha256};

use crate::api::{ApiError, AppState};
use crate::store::accounts::SessionOwner;
use crate::store::{StudentRow, TeacherRow};

/// The session cookie's name.
pub const COOKIE: &str = "arena_session";
/// How long a session lasts: a school term.
pub const SESSION_MS: i64 = 120 * 24 * 3600 * 1000;

/// The hash an unknown teacher name is checked against: made once, with the parameters every real hash has, so
/// that checking it takes as long as checking a real one.
pub fn stand_in_hash() -> &'static str {
    static HASH: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HASH.get_or_init(|| hash_password(&random_hex(16)).unwrap_or_default())
}

/// An argon2id hash (PHC string) of `password`.
pub fn hash_password(password: &str) -> anyhow::Result<String> {
    Argon2::default()
        .hash_password(password.as_bytes())
        .map(|hash| hash.to_string())
        .map_err(|e| anyhow::anyhow!("cannot hash the password: {e}"))
}

/// Whether `password` matches the stored `hash`.
pub fn verify_password(password: &str, hash: &str) -> bool {
    PasswordHash::new(hash).is_ok_and(|parsed| Argon2::default().verify_password(password.as_bytes(), &parsed).is_ok())
}

/// `bytes` random bytes from the OS, as lowercase hex.
pub fn random_hex(bytes: usize) -> String {
    let mut buffer = vec![0u8; bytes];
    getrandom::fill(&mut buffer).unwrap_or_else(|e| panic!("the OS random source failed: {e}"));
    buffer.iter().map(|b| format!("{b:02x}")).collect()
}

/// A random code of `length` characters a student can type: capitals and digits without 0/O, 1/I/L.
pub fn random_code(length: usize) -> String {
    const ALPHABET: &[u8] = b"ABCDEFGHJKMNPQRSTUVWXYZ23456789";
    let mut buffer = vec![0u8; length];
    getrandom::fill(&mut buffer).unwrap_or_else(|e| panic!("the OS random source failed: {e}"));
    buffer.iter().map(|b| ALPHABET[usize::from(*b) % ALPHABET.len()] as char).collect()
}

/// A random PIN of `digits` digits.
pub fn random_pin(digits: usize) -> String {
    let mut buffer = vec![0u8; digits];
    getrandom::fill(&mut buffer).unwrap_or_else(|e| panic!("the OS random source failed: {e}"));
    buffer.iter().map(|b| char::from(b'0' + b % 10)).collect()
}

/// The SHA-256 of a session token, as stored.
pub fn token_hash(token: &str) -> String {
    Sha256::digest(token.as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
}

/// The caller of a request, from its bearer token or session cookie.
#[derive(Clone, Debug)]
pub enum Caller {
    /// A logged-in teacher.
    Teacher(TeacherRow),
    /// A student who joined a class.
    Student(StudentRow),
}

impl Caller {
    /// The teacher, or 403 for a student.
    pub fn teacher(&self) -> Result<&TeacherRow, ApiError> {
        match self {
            Self::Teacher(teacher) => Ok(teacher),
            Self::Student(_) => Err(ApiError::forbidden("only a teacher can do this")),
        }
    }

    /// The student, or 403 for a teacher.
    pub fn student(&self) -> Result<&StudentRow, ApiError> {
        match self {
            Self::Student(student) => Ok(student),
            Self::Teacher(_) => Err(ApiError::forbidden("only a student can do this (join a class with its code)")),
        }
    }
}

/// The session token of a request and whether it came in a cookie.
pub fn request_token(headers: &HeaderMap) -> Option<(String, bool)> {
    if let Some(value) = headers.get(header::AUTHORIZATION).and_then(|v| v.to_str().ok())
        && let Some(token) = value.strip_prefix("Bearer ")
    {
        return Some((token.trim().to_owned(), false));
    }
    let cookies = headers.get_all(header::COOKIE);
    for value in cookies.iter().filter_map(|v| v.to_str().ok()) {
        for pair in value.split(';') {
            if let Some(token) = pair.trim().strip_prefix(COOKIE).and_then(|rest| rest.strip_prefix('=')) {
                return Some((token.to_owned(), true));
            }
        }
    }
    None
}

impl FromRequestParts<AppState> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, Self::Rejection> {
        // A browser's EventSource (the live standings, a grade awaited) cannot send headers: those streams, and only they, may carry
        // `?access_token=` (a token in a URL ends up in logs and histories, so nowhere else takes one).
        let from_query = || {
            let query = parts.uri.query()?;
            let token = query.split('&').find_map(|pair| pair.strip_prefix("access_token="))?;
            // (Under the nested `/api` router the path is seen without that prefix.)
            let path = parts.uri.path();
            let stream =
                (path.contains("/competitions/") || path.contains("/submissions/")) && path.ends_with("/events");
            (parts.method == Method::GET && stream).then(|| (token.to_owned(), false))
        };
        let Some((token, from_cookie)) = request_token(&parts.headers).or_else(from_query) else {
            return Err(ApiError::unauthorized(
                "log in first (send the session token as `Authorization: Bearer TOKEN`)",
            ));
        };
        let Some(session) = state.store.session(&token_hash(&token)).await? else {
            return Err(ApiError::unauthorized("this session has ended or does not exist: log in again")
                .with_code("session_ended", serde_json::Value::Null));
        };
        let changes = !matches!(parts.method, Method::GET | Method::HEAD | Method::OPTIONS);
        if from_cookie && changes {
            let sent = parts.headers.get("x-csrf-token").and_then(|v| v.to_str().ok()).unwrap_or("");
            if sent != session.csrf {
                return Err(ApiError::forbidden(
                    "missing or wrong X-CSRF-Token header (a change made with the session cookie must send the csrf token from the login)",
                ));
            }
        }
        Ok(match session.owner {
            SessionOwner::Teacher(teacher) => Self::Teacher(teacher),
            SessionOwner::Student(student) => Self::Student(student),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_password_verifies_against_its_hash_and_nothing_else() {
        let hash = hash_password("correct horse").unwrap_or_default();
        assert!(hash.starts_with("$argon2id$"));
        assert!(verify_password("correct horse", &hash));
        assert!(!verify_password("correct horsE", &hash));
        assert!(!verify_password("correct horse", "not a hash"));
    }

    #[test]
    fn codes_and_pins_are_easy_to_type() {
        let code = random_code(6);
        assert_eq!(code.len(), 6);
        assert!(code.chars().all(|c| c.is_ascii_uppercase() || c.is_ascii_digit()));
        assert!(!code.contains(['0', 'O', '1', 'I', 'L']));
        assert!(random_pin(6).chars().all(|c| c.is_ascii_digit()));
        assert_ne!(random_hex(16), random_hex(16));
    }
}
