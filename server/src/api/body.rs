//! The JSON body of a request, refused with a JSON error that says what is wrong (the field and the position for
//! bad JSON, the size limit for a body too big) instead of axum's plain-text rejections. Read with
//! `lessons::json`, so the blocks of a long program (deeper than serde_json's default 128 levels) are accepted
//! while nesting stays bounded.

use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::StatusCode;
use axum::http::header::CONTENT_TYPE;
use lessons::json::JsonProblem;
use serde::de::DeserializeOwned;

use super::ApiError;

/// A JSON request body of type `T`.
pub struct Body<T>(pub T);

impl<T: DeserializeOwned, S: Send + Sync> FromRequest<S> for Body<T> {
    type Rejection = ApiError;

    async fn from_request(request: Request, state: &S) -> Result<Self, Self::Rejection> {
        let media_type = request.headers().get(CONTENT_TYPE).and_then(|v| v.to_str().ok()).unwrap_or_default();
        let media_type = media_type.split(';').next().unwrap_or_default().trim();
        if media_type != "application/json" && !media_type.ends_with("+json") {
            return Err(ApiError::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "send the body as JSON with `Content-Type: application/json`".to_owned(),
            ));
        }
        let bytes = Bytes::from_request(request, state).await.map_err(|rejection| match rejection.status() {
            StatusCode::PAYLOAD_TOO_LARGE => ApiError::too_large(format!(
                "the request is too big (at most {} KiB): a program that long cannot be right",
                crate::limits::BODY_LIMIT_BYTES / 1024
            )),
            status => ApiError::new(status, rejection.body_text()),
        })?;
        // Deep enough for the blocks of a long program (a stack nests two levels a block), bounded all the same.
        match lessons::json::from_slice::<T>(&bytes) {
            Ok(value) => Ok(Self(value)),
            Err(JsonProblem::Syntax(message)) => Err(ApiError::new(
                StatusCode::BAD_REQUEST,
                format!("Failed to parse the request body as JSON: {message}"),
            )),
            Err(JsonProblem::Data(message)) => Err(ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                format!("Failed to deserialize the JSON body into the target type: {message}"),
            )),
        }
    }
}
