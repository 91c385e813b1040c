//! API errors: a status and a JSON body `{ "error": "what went wrong and what to do", "field": "…", "code": "…",
//! "params": {…} }`. The errors a student can meet carry a stable `code` (and the values its sentence needs), so
//! the page says them in the student's language; `error` is the English sentence. Database
//! failures are logged on the server (without the request's data) and reach the client as a plain 500.

use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};

/// An error answer.
#[derive(Debug)]
pub struct ApiError {
    status: StatusCode,
    message: String,
    field: Option<&'static str>,
    code: Option<&'static str>,
    params: serde_json::Value,
}

impl ApiError {
    pub(crate) fn new(status: StatusCode, message: impl Into<String>) -> Self {
        Self { status, message: message.into(), field: None, code: None, params: serde_json::Value::Null }
    }

    /// The same error with a stable `code` for the page to translate, and the values its sentence names.
    #[must_use]
    pub fn with_code(self, code: &'static str, params: serde_json::Value) -> Self {
        Self { code: Some(code), params, ..self }
    }

    /// 400: the request is malformed.
    pub fn bad_request(message: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, message)
    }

    /// 422 naming the field that is wrong.
    pub fn invalid(field: &'static str, message: impl Into<String>) -> Self {
        Self { field: Some(field), ..Self::new(StatusCode::UNPROCESSABLE_ENTITY, message) }
    }

    /// 401: not logged in.
    pub fn unauthorized(message: impl Into<String>) -> Self {
        Self::new(StatusCode::UNAUTHORIZED, message)
    }

    /// 403: logged in, but not allowed.
    pub fn forbidden(message: impl Into<String>) -> Self {
        Self::new(StatusCode::FORBIDDEN, message)
    }

    /// 404.
    pub fn not_found(message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, message)
    }

    /// 409: conflicts with what is stored (a taken nickname).
    pub fn conflict(message: impl Into<String>) -> Self {
        Self::new(StatusCode::CONFLICT, message)
    }

    /// 413: too big.
    pub fn too_large(message: impl Into<String>) -> Self {
        Self::new(StatusCode::PAYLOAD_TOO_LARGE, message)
    }

    /// 429: too many at once.
    pub fn too_many(message: impl Into<String>) -> Self {
        Self::new(StatusCode::TOO_MANY_REQUESTS, message)
    }

    /// 503: busy now, try again shortly (with a `Retry-After` the page honours).
    pub fn busy(message: impl Into<String>) -> Self {
        Self::new(StatusCode::SERVICE_UNAVAILABLE, message).with_code("busy", serde_json::Value::Null)
    }

    /// 500.
    pub fn internal() -> Self {
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the server could not do this; try again, and tell the teacher if it keeps happening",
        )
        .with_code("internal", serde_json::Value::Null)
    }
}

impl From<sqlx::Error> for ApiError {
    fn from(error: sqlx::Error) -> Self {
        eprintln!("database error: {error}");
        Self::internal()
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut body = serde_json::json!({ "error": self.message });
        if let Some(field) = self.field {
            body["field"] = field.into();
        }
        if let Some(code) = self.code {
            body["code"] = code.into();
            if !self.params.is_null() {
                body["params"] = self.params;
            }
        }
        (self.status, Json(body)).into_response()
    }
}

/// An `/api/…` path nobody answers.
pub async fn no_such_endpoint(uri: axum::http::Uri) -> ApiError {
    ApiError::not_found(format!("there is no API endpoint {} (the list: /api/openapi.json)", uri.path()))
}

/// Any other path when the server runs without the web app's files.
pub async fn no_site() -> (StatusCode, &'static str) {
    (
        StatusCode::NOT_FOUND,
        "This Junior Arena server runs without the web app: start it with --site web/dist (built by `cargo xtask serve`).",
    )
}
