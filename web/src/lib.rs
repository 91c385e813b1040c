//! The Junior Arena browser app: the simulator view, controls, console, plots and replay timeline (egui + wgpu), and the JS API.
//!
//! The simulation logic lives in [`session`] (plain Rust, tested natively);
//! [`app`] and [`view`] draw it with egui; the `web` module (wasm only) starts
//! eframe on a canvas and exposes the `WebHandle` that the page's JavaScript
//! (`window.juniorArena`, the DOM controls and editors) calls.

#![forbid(unsafe_code)]

pub mod app;
mod costume;
mod elements;
pub mod history;
mod props;
pub mod session;
pub mod view;

#[cfg(target_arch = "wasm32")]
mod web;
