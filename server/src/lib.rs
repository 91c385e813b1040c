//! The Junior Arena classroom server (`arena serve`, `arena worker`): teachers and their classes, students who join
//! with a class code, submissions graded by worker processes from a durable job queue in SQLite (the embedded
//! default) or PostgreSQL, and the web app. Modules: `store` (the tables and the queue), `auth` (passwords,
//! sessions, CSRF), `api` (the HTTP JSON API, `/api/openapi.json`), `limits` (sizes, rates, security headers),
//! `worker` (grading and match jobs), `matches` (playing one competition match), `packs` (built-in lessons and
//! packs published to a class), `tables` (standings and brackets
//! from stored results), `bracket` (a knockout's next rounds, added as matches finish), `serve` (the server and its
//! local workers).

pub mod api;
pub mod auth;
pub mod bracket;
pub mod connections;
pub mod limits;
pub mod matches;
pub mod packs;
pub mod serve;
pub mod store;
pub mod tables;
pub mod worker;

pub use limits::Limits;
pub use serve::{DATABASE_ENV, ServeOptions, serve};
pub use store::{Location, Store};
pub use worker::{WorkerOptions, run as run_worker};
