//! `GET /api/openapi.json`: the API described as OpenAPI 3.1 (`server/openapi.json`, checked against the router by
//! a test so that no endpoint goes undocumented).

use axum::http::header;
use axum::response::IntoResponse;

/// The OpenAPI document.
pub const OPENAPI: &str = include_str!("../../openapi.json");

/// `GET /api/openapi.json`.
pub async fn openapi() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "application/json")], OPENAPI)
}
