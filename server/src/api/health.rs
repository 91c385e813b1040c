//! `GET /api/health` (is the server up, which database, how long the queue is) and `GET /api/lessons`.

use axum::Json;
use axum::extract::State;
use serde_json::{Value, json};

use super::{ApiError, AppState};

/// `GET /api/health`.
pub async fn health(State(state): State<AppState>) -> Result<Json<Value>, ApiError> {
    let jobs = state.store.job_counts().await?;
    Ok(Json(json!({
        "status": "ok",
        "version": env!("CARGO_PKG_VERSION"),
        "engine": sim_core::ENGINE_VERSION,
        "database": state.store.dialect().name(),
        "jobs": jobs,
    })))
}

/// `GET /api/plans`: the suggested ten-week course plans.
pub async fn plans() -> Json<Value> {
    Json(serde_json::to_value(lessons::plan::builtin_plans()).unwrap_or(Value::Null))
}

/// `GET /api/lessons`: the lesson packs this server grades.
pub async fn lessons() -> Json<Value> {
    Json(serde_json::to_value(lessons::builtin_packs()).unwrap_or(Value::Null))
}
