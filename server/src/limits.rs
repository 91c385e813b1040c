//! Limits and safety around every request: the body size, requests per client (a keyed token bucket, governor),
//! and the security headers on every answer — a content-security policy that lets the page run only its own
//! scripts and wasm, no framing, no MIME sniffing. Program size and waiting submissions are checked where they
//! arrive (`api::submissions`).

use std::net::IpAddr;
use std::num::NonZeroU32;
use std::sync::Arc;

use axum::Router;
use axum::extract::{ConnectInfo, DefaultBodyLimit, Request, State};
use axum::http::{HeaderName, HeaderValue, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use governor::{DefaultKeyedRateLimiter, Quota, RateLimiter};
use tower_http::set_header::SetResponseHeaderLayer;

use crate::api::ApiError;
use crate::connections::ClientAddr;

/// The largest request body accepted.
pub const BODY_LIMIT_BYTES: usize = 512 * 1024;

/// The page's content-security policy: its own scripts and wasm (`wasm-unsafe-eval` compiles the simulator) and
/// the one inline script of the judges' sheets (by its hash), inline styles (Blockly and CodeMirror set them),
/// pictures from itself and `data:`/`blob:` URLs, workers from itself (the grader), nothing framed, no plugins.
pub fn content_security_policy() -> String {
    use base64::Engine as _;
    use sha2::Digest as _;
    let sheets = sha2::Sha256::digest(sim_core::dance::sheet_html::sheet_script().as_bytes());
    let sheets = base64::engine::general_purpose::STANDARD.encode(sheets);
    format!(
        "default-src 'self'; script-src 'self' 'wasm-unsafe-eval' 'sha256-{sheets}'; style-src 'self' 'unsafe-inline'; \
         img-src 'self' data: blob:; media-src 'self' blob:; connect-src 'self'; worker-src 'self' blob:; \
         object-src 'none'; base-uri 'self'; form-action 'self'; frame-ancestors 'none'"
    )
}

/// Sizes and rates.
#[derive(Clone)]
pub struct Limits {
    /// The largest program accepted, in bytes.
    pub program_bytes: usize,
    /// How many of a student's submissions may wait for a grade at once.
    pub waiting_per_student: i64,
    /// Requests per second per client, and the burst above it.
    pub requests_per_second: u32,
    /// The burst.
    pub burst: u32,
    /// Behind a reverse proxy every request comes from the proxy: count each client by the address the proxy
    /// appended to `X-Forwarded-For` instead.
    pub behind_proxy: bool,
    limiter: Arc<DefaultKeyedRateLimiter<IpAddr>>,
    /// Requests with a session token count against the session (so a class behind one school address is not
    /// throttled as one client) …
    per_session: Arc<DefaultKeyedRateLimiter<String>>,
    /// … and, together, against a ceiling per address [`SHARED_ADDRESS_FACTOR`] times higher.
    per_address_with_sessions: Arc<DefaultKeyedRateLimiter<IpAddr>>,
    /// Requests seen, to forget idle clients now and then.
    seen: Arc<std::sync::atomic::AtomicU64>,
    /// Password checks running at once (each argon2 check takes ≈ 19 MiB and a core for ≈ 0.1 s): a crowd of
    /// logins waits its turn briefly, then is told to try again, instead of taking the memory of the machine.
    pub hashing: Arc<tokio::sync::Semaphore>,
}

/// Password checks that may run at once.
pub const CONCURRENT_PASSWORD_CHECKS: usize = 4;
/// How long a login waits for a turn before it is answered 503 (try again).
pub const PASSWORD_CHECK_WAIT: std::time::Duration = std::time::Duration::from_secs(5);

impl Limits {
    /// Limits with `requests_per_second` (and a burst of `burst`) per client address.
    pub fn new(program_bytes: usize, waiting_per_student: i64, requests_per_second: u32, burst: u32) -> Self {
        let per_second = NonZeroU32::new(requests_per_second.max(1)).unwrap_or(NonZeroU32::MIN);
        let burst_size = NonZeroU32::new(burst.max(1)).unwrap_or(NonZeroU32::MIN);
        let quota = Quota::per_second(per_second).allow_burst(burst_size);
        let limiter = Arc::new(RateLimiter::keyed(quota));
        let per_session = Arc::new(RateLimiter::keyed(quota));
        let shared =
            |n: NonZeroU32| n.saturating_mul(NonZeroU32::new(SHARED_ADDRESS_FACTOR).unwrap_or(NonZeroU32::MIN));
        let shared_quota = Quota::per_second(shared(per_second)).allow_burst(shared(burst_size));
        let per_address_with_sessions = Arc::new(RateLimiter::keyed(shared_quota));
        let seen = Arc::default();
        let hashing = Arc::new(tokio::sync::Semaphore::new(CONCURRENT_PASSWORD_CHECKS));
        Self {
            program_bytes,
            waiting_per_student,
            requests_per_second,
            burst,
            behind_proxy: false,
            limiter,
            per_session,
            per_address_with_sessions,
            seen,
            hashing,
        }
    }

    /// The same limits, counting clients by `X-Forwarded-For` when `behind_proxy`.
    pub fn with_proxy(self, behind_proxy: bool) -> Self {
        Self { behind_proxy, ..self }
    }
}

/// The address a request's client is counted under: the connection's, or behind a proxy the last address in
/// `X-Forwarded-For` — the one the proxy itself appended (whatever a client writes there comes before it).
fn client_address(request: &Request, behind_proxy: bool) -> Option<IpAddr> {
    let connection = request.extensions().get::<ConnectInfo<ClientAddr>>().map(|info| info.0.0.ip());
    if !behind_proxy {
        return connection;
    }
    let forwarded = request
        .headers()
        .get_all("x-forwarded-for")
        .iter()
        .filter_map(|value| value.to_str().ok())
        .flat_map(|value| value.split(','))
        .filter_map(|address| address.trim().parse::<IpAddr>().ok())
        .next_back();
    forwarded.or(connection)
}

impl Default for Limits {
    /// 64 KiB programs, 5 waiting submissions per student, 30 requests per second per client (bursts of 120: a
    /// page load fetches some 30 files).
    fn default() -> Self {
        Self::new(64 * 1024, 5, 30, 120)
    }
}

/// How many times more requests an address may send in all when they come with sessions: a class of 30 behind
/// one school address, each student within its own limit.
pub const SHARED_ADDRESS_FACTOR: u32 = 10;

async fn rate_limit(State(limits): State<Limits>, request: Request, next: Next) -> Response {
    use std::sync::atomic::Ordering;
    // Forget clients not seen lately, so that made-up tokens cannot grow the tables for ever.
    if limits.seen.fetch_add(1, Ordering::Relaxed) % 10_000 == 9_999 {
        for limiter in [&limits.limiter, &limits.per_address_with_sessions] {
            limiter.retain_recent();
            limiter.shrink_to_fit();
        }
        limits.per_session.retain_recent();
        limits.per_session.shrink_to_fit();
    }
    let ip = client_address(&request, limits.behind_proxy);
    let session = crate::auth::request_token(request.headers()).map(|(token, _)| crate::auth::token_hash(&token));
    let refused = match (&session, ip) {
        (Some(session), ip) => {
            limits.per_session.check_key(session).is_err()
                || ip.is_some_and(|ip| limits.per_address_with_sessions.check_key(&ip).is_err())
        }
        (None, Some(ip)) => limits.limiter.check_key(&ip).is_err(),
        (None, None) => false,
    };
    if refused {
        let mut response = ApiError::too_many(format!(
            "too many requests from this computer (more than {} a second): wait a moment and try again",
            limits.requests_per_second
        ))
        .with_code("rate_limited", serde_json::json!({ "rate": limits.requests_per_second }))
        .into_response();
        response.headers_mut().insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
        return response;
    }
    next.run(request).await
}

/// `app` with the body limit, the rate limit and the security headers.
pub fn apply(app: Router, limits: &Limits) -> Router {
    let set = |name: HeaderName, value: &'static str| {
        SetResponseHeaderLayer::if_not_present(name, HeaderValue::from_static(value))
    };
    let policy =
        HeaderValue::from_str(&content_security_policy()).unwrap_or(HeaderValue::from_static("default-src 'self'"));
    app.layer(DefaultBodyLimit::max(BODY_LIMIT_BYTES))
        .layer(middleware::from_fn_with_state(limits.clone(), rate_limit))
        .layer(SetResponseHeaderLayer::if_not_present(header::CONTENT_SECURITY_POLICY, policy))
        .layer(set(header::X_CONTENT_TYPE_OPTIONS, "nosniff"))
        .layer(set(header::X_FRAME_OPTIONS, "DENY"))
        .layer(set(header::REFERRER_POLICY, "same-origin"))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use base64::Engine as _;
    use sha2::Digest as _;

    #[test]
    fn behind_a_proxy_clients_are_counted_by_the_address_the_proxy_appended() {
        let request = |forwarded: &[&str]| {
            let mut builder = axum::http::Request::builder().uri("/api/health");
            for value in forwarded {
                builder = builder.header("x-forwarded-for", *value);
            }
            let mut request = builder.body(axum::body::Body::empty()).unwrap();
            let proxy: std::net::SocketAddr = "127.0.0.1:50000".parse().unwrap();
            request.extensions_mut().insert(axum::extract::ConnectInfo(crate::connections::ClientAddr(proxy)));
            request
        };
        let ip = |text: &str| text.parse::<std::net::IpAddr>().unwrap();
        // A client's own (possibly made-up) entries come first; the proxy's is last.
        let spoofed = request(&["6.6.6.6, 10.0.0.7"]);
        assert_eq!(super::client_address(&spoofed, true), Some(ip("10.0.0.7")));
        assert_eq!(super::client_address(&spoofed, false), Some(ip("127.0.0.1")), "not behind a proxy: ignored");
        assert_eq!(super::client_address(&request(&["1.2.3.4", "10.0.0.8"]), true), Some(ip("10.0.0.8")));
        assert_eq!(super::client_address(&request(&["not an address"]), true), Some(ip("127.0.0.1")));
        assert_eq!(super::client_address(&request(&[]), true), Some(ip("127.0.0.1")));
    }

    #[test]
    fn the_policy_allows_the_judges_sheets_script_exactly_as_the_page_has_it() {
        let scenario = sim_core::builtin::scenario("dance-stage").unwrap().unwrap();
        let world = sim_core::World::new(scenario.clone(), std::collections::BTreeMap::new()).unwrap();
        let html = sim_core::dance::sheet_html::sheets_html("Stars", &scenario, &world.outcome(), 1);
        let script = html.split("<script>").nth(1).unwrap().split("</script>").next().unwrap();
        let hash = base64::engine::general_purpose::STANDARD.encode(sha2::Sha256::digest(script.as_bytes()));
        assert!(super::content_security_policy().contains(&format!("'sha256-{hash}'")));
        assert_eq!(html.matches("<script").count(), 1, "one script, no inline handlers");
        assert!(!html.contains("onclick="));
    }
}
