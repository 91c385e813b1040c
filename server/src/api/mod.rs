//! The HTTP JSON API (documented in `docs/API.md`, served as OpenAPI at `/api/openapi.json`) and the web app's
//! files. Every endpoint checks who is calling ([`crate::auth::Caller`]) and what they may see: a student only
//! their own work, a teacher only their own classes.

mod body;
mod classes;
mod competitions;
mod errors;
mod health;
pub mod openapi;
mod packs;
mod submissions;
mod teachers;

use std::path::PathBuf;

use axum::Router;
use axum::routing::{delete, get, post};

pub use errors::ApiError;

use crate::limits::Limits;
use crate::store::Store;

/// What every handler can reach.
#[derive(Clone)]
pub struct AppState {
    /// The data.
    pub store: Store,
    /// Sizes and rates.
    pub limits: Limits,
}

/// The API routes under `/api`, and the web app from `site` (when there is one) for every other path.
pub fn router(state: AppState, site: Option<PathBuf>) -> Router {
    let api = Router::new()
        .route("/health", get(health::health))
        .route("/openapi.json", get(openapi::openapi))
        .route("/lessons", get(health::lessons))
        .route("/plans", get(health::plans))
        .route("/teachers/login", post(teachers::login))
        .route("/logout", post(teachers::logout))
        .route("/me", get(teachers::me))
        .route("/classes", post(classes::create).get(classes::list))
        .route("/classes/{code}", get(classes::show))
        .route("/classes/{code}/join", post(classes::join))
        .route("/classes/{code}/login", post(classes::student_login))
        .route("/classes/{code}/students/{id}/pin", post(classes::new_pin))
        .route("/classes/{code}/grades.csv", get(classes::grades_csv))
        .route("/classes/{code}/competitions", get(competitions::of_class))
        .route("/classes/{code}/packs", get(packs::list).put(packs::publish))
        .route("/classes/{code}/packs/{pack}", delete(packs::unpublish))
        .route("/competitions", post(competitions::create))
        .route("/competitions/{id}", get(competitions::show))
        .route("/competitions/{id}/events", get(competitions::events))
        .route("/competitions/{id}/replays/{fixture}", get(competitions::replay))
        .route("/submissions", post(submissions::submit).get(submissions::mine))
        .route("/submissions/{id}", get(submissions::show))
        .route("/submissions/{id}/replays", get(submissions::replays))
        .route("/submissions/{id}/events", get(submissions::events))
        .fallback(errors::no_such_endpoint);
    let app = Router::new().nest("/api", api.with_state(state.clone()));
    let app = match site {
        // Precompressed (brotli, gzip) as built; `no-cache` so that a new version is picked up at once (the browser
        // still revalidates cheaply with Last-Modified).
        Some(dir) => app.fallback_service(
            tower::ServiceBuilder::new()
                .layer(tower_http::set_header::SetResponseHeaderLayer::overriding(
                    axum::http::header::CACHE_CONTROL,
                    axum::http::HeaderValue::from_static("no-cache"),
                ))
                .service(
                    tower_http::services::ServeDir::new(&dir)
                        .precompressed_br()
                        .precompressed_gzip()
                        .append_index_html_on_directories(true),
                ),
        ),
        None => app.fallback(errors::no_site),
    };
    crate::limits::apply(app, &state.limits)
}
