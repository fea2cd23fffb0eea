//! The console's HTTP application (axum): the pages, the JSON actions, the live view, and
//! who may do what.
//!
//! Access rules (spec/console.md, "Access"):
//! - Bound to loopback, no token is needed; bound to any other address a token is (given with
//!   `--token` or generated at start and printed). With a token, every `/api` request must carry
//!   it (`X-Console-Token` header, or `?token=` on the live view's WebSocket, which a browser
//!   cannot give headers).
//! - Every state-changing request (POST) is refused when its `Origin` is not this console's
//!   own, or when the browser marks it cross-site (`Sec-Fetch-Site`), and on loopback when the
//!   `Host` is not a loopback name of this port (a DNS-rebinding page).
//! - One browser session controls the cell (`POST /api/session`, kept while the page polls);
//!   the others watch. Cancel is open to every session that may see the console: it only stops.

use super::cell::CellFile;
use super::hardware::View;
use super::worker::{ActionError, Command, Shared};
use crate::measure::compensate::TransformModel;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path as UrlPath, Query, Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::Deserialize;
use serde_json::{json, Value};
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

//= spec/console.md#pages
//# The console MUST serve its pages from the binary, with no file or build step outside it.
const INDEX_HTML: &str = include_str!("assets/index.html");
const APP_JS: &str = include_str!("assets/app.js");
const STYLE_CSS: &str = include_str!("assets/style.css");

/// How long a controlling session keeps control without polling.
pub const CONTROL_LEASE: Duration = Duration::from_secs(10);

/// Who may use the console: the bound address, the token, the controlling session.
#[derive(Clone, Debug)]
pub struct Access {
    /// The address the console is bound to.
    pub address: SocketAddr,
    /// The access token (None: loopback without a token).
    pub token: Option<String>,
    control: Arc<Mutex<Option<(String, Instant)>>>,
}

/// 128 random bits as 32 hexadecimal digits.
fn random_hex() -> String {
    let v: u128 = rand::random();
    format!("{v:032x}")
}

impl Access {
    /// The rules for a console bound at `address`: `token` if given, else a generated token
    /// unless the address is loopback.
    pub fn new(address: SocketAddr, token: Option<String>) -> Self {
        //= spec/console.md#access
        //# Bound to an address other than loopback, the console MUST require an access token,
        //# generated at start when none is given.
        let token = token.or_else(|| (!address.ip().is_loopback()).then(random_hex));
        Self {
            address,
            token,
            control: Arc::new(Mutex::new(None)),
        }
    }

    /// The address to open in a browser (with the token when one is needed).
    pub fn url(&self) -> String {
        let host = if self.address.ip().is_unspecified() {
            format!("localhost:{}", self.address.port())
        } else {
            self.address.to_string()
        };
        match &self.token {
            Some(t) => format!("http://{host}/?token={t}"),
            None => format!("http://{host}/"),
        }
    }

    fn host_allowed(&self, host: Option<&str>) -> bool {
        if !self.address.ip().is_loopback() {
            // Elsewhere the token guards every request; any Host name may reach the machine.
            return true;
        }
        let Some(host) = host else { return false };
        let port = self.address.port();
        [
            format!("127.0.0.1:{port}"),
            format!("localhost:{port}"),
            format!("[::1]:{port}"),
            self.address.to_string(),
        ]
        .iter()
        .any(|h| h.eq_ignore_ascii_case(host))
    }

    fn token_ok(&self, headers: &HeaderMap, query: Option<&str>) -> bool {
        let Some(t) = &self.token else { return true };
        let given = headers
            .get("x-console-token")
            .and_then(|v| v.to_str().ok())
            .map(str::to_string)
            .or_else(|| {
                query.and_then(|q| {
                    q.split('&')
                        .find_map(|kv| kv.strip_prefix("token=").map(str::to_string))
                })
            });
        // Constant-time comparison of equal-length strings.
        given.is_some_and(|g| {
            g.len() == t.len()
                && g.bytes()
                    .zip(t.bytes())
                    .fold(0u8, |acc, (a, b)| acc | (a ^ b))
                    == 0
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Option<(String, Instant)>> {
        self.control.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Whether `session` controls the cell now (and keeps its lease).
    fn is_controller(&self, session: Option<&str>) -> bool {
        let mut c = self.lock();
        match (c.as_mut(), session) {
            (Some((id, seen)), Some(s)) if id == s && seen.elapsed() < CONTROL_LEASE => {
                *seen = Instant::now();
                true
            }
            _ => false,
        }
    }

    fn controller_present(&self) -> bool {
        self.lock()
            .as_ref()
            .is_some_and(|(_, seen)| seen.elapsed() < CONTROL_LEASE)
    }

    fn claim(&self, session: Option<&str>) -> Result<String, String> {
        let mut c = self.lock();
        match c.as_mut() {
            Some((id, seen)) if Some(id.as_str()) == session => {
                *seen = Instant::now();
                Ok(id.clone())
            }
            //= spec/console.md#access
            //# While one session controls the cell, a second session MUST NOT be given control.
            Some((_, seen)) if seen.elapsed() < CONTROL_LEASE => Err(
                "another session controls the cell; this page watches (control is free \
                 again 10 s after that page is closed)"
                    .into(),
            ),
            _ => {
                let id = random_hex();
                *c = Some((id.clone(), Instant::now()));
                Ok(id)
            }
        }
    }

    fn release(&self, session: Option<&str>) {
        let mut c = self.lock();
        if c.as_ref()
            .is_some_and(|(id, _)| Some(id.as_str()) == session)
        {
            *c = None;
        }
    }
}

#[derive(Clone)]
struct App {
    shared: Arc<Shared>,
    access: Access,
}

fn error(status: StatusCode, message: impl Into<String>) -> Response {
    (status, Json(json!({ "error": message.into() }))).into_response()
}

/// The checks every request passes before its handler (see the module's access rules).
async fn guard(State(app): State<App>, req: Request, next: Next) -> Response {
    let headers = req.headers();
    let host = headers.get(header::HOST).and_then(|v| v.to_str().ok());
    if !app.access.host_allowed(host) {
        return error(
            StatusCode::FORBIDDEN,
            format!("Host {host:?} is not this console's address"),
        );
    }
    let path = req.uri().path();
    if path.starts_with("/api/") {
        //= spec/console.md#access
        //# With a token, every request to the console's interface without it MUST be refused
        //# and change nothing.
        if !app.access.token_ok(headers, req.uri().query()) {
            return error(
                StatusCode::UNAUTHORIZED,
                "the access token is missing or wrong: open the address printed by \
                 `drillvision serve`",
            );
        }
        // The live view's WebSocket is a GET that a page of another site could open too.
        let changes = req.method() != Method::GET && req.method() != Method::HEAD;
        if changes || path == "/api/live" {
            //= spec/console.md#access
            //# A state-changing request whose Origin is not the console's own, or that the
            //# browser marks cross-site, MUST be refused and change nothing.
            let origin = headers.get(header::ORIGIN).and_then(|v| v.to_str().ok());
            if let Some(o) = origin {
                let own = host.map(|h| format!("http://{h}"));
                if own
                    .as_deref()
                    .map(|own| !own.eq_ignore_ascii_case(o))
                    .unwrap_or(true)
                {
                    return error(
                        StatusCode::FORBIDDEN,
                        format!("cross-site request from {o} refused"),
                    );
                }
            }
            let site = headers.get("sec-fetch-site").and_then(|v| v.to_str().ok());
            if site == Some("cross-site") || site == Some("same-site") {
                return error(StatusCode::FORBIDDEN, "cross-site request refused");
            }
        }
    }
    let mut r = next.run(req).await;
    let h = r.headers_mut();
    h.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    r
}

/// The console's application: pages, actions and the live view, behind the access rules.
pub fn router(shared: Arc<Shared>, access: Access) -> Router {
    let app = App { shared, access };
    Router::new()
        .route("/", get(index))
        .route(
            "/app.js",
            get(|| async { asset(APP_JS, "text/javascript") }),
        )
        .route("/style.css", get(|| async { asset(STYLE_CSS, "text/css") }))
        .route("/api/state", get(state))
        .route("/api/session", post(claim))
        .route("/api/session/release", post(release))
        .route("/api/cell", get(cell_get).post(cell_post))
        .route("/api/light", post(light))
        .route("/api/camera", post(camera))
        .route("/api/view", post(view))
        .route("/api/calibrate", post(calibrate))
        .route("/api/calibration/save", post(save_calibration))
        .route("/api/hole", post(select_hole))
        .route("/api/approach", post(approach))
        .route("/api/search", post(search))
        .route("/api/measure", post(measure))
        .route("/api/compensate", post(compensate))
        .route("/api/budget", post(budget))
        .route("/api/budget/file/{name}", get(budget_file))
        .route("/api/cancel", post(cancel))
        .route("/api/live", get(live))
        .layer(axum::middleware::from_fn_with_state(app.clone(), guard))
        .with_state(app)
}

fn asset(body: &'static str, mime: &'static str) -> Response {
    ([(header::CONTENT_TYPE, mime)], body).into_response()
}

async fn index() -> Response {
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (
                header::CONTENT_SECURITY_POLICY,
                "default-src 'self'; img-src 'self' blob: data:; connect-src 'self'; \
                 style-src 'self'; script-src 'self'; frame-ancestors 'none'",
            ),
        ],
        INDEX_HTML,
    )
        .into_response()
}

fn session(headers: &HeaderMap) -> Option<&str> {
    headers
        .get("x-console-session")
        .and_then(|v| v.to_str().ok())
}

async fn state(State(app): State<App>, headers: HeaderMap) -> Response {
    let controller = app.access.is_controller(session(&headers));
    let mut v = serde_json::to_value(app.shared.status()).unwrap_or(Value::Null);
    v["you"] = json!(if controller { "controller" } else { "watcher" });
    v["controller_present"] = json!(app.access.controller_present());
    v["busy"] = json!(app.shared.is_busy());
    v["token_required"] = json!(app.access.token.is_some());
    Json(v).into_response()
}

async fn claim(State(app): State<App>, headers: HeaderMap) -> Response {
    match app.access.claim(session(&headers)) {
        Ok(id) => Json(json!({ "session": id })).into_response(),
        Err(e) => error(StatusCode::CONFLICT, e),
    }
}

async fn release(State(app): State<App>, headers: HeaderMap) -> Response {
    app.access.release(session(&headers));
    Json(json!({ "released": true })).into_response()
}

/// Runs `cmd` for the controlling session.
async fn act(app: &App, headers: &HeaderMap, cmd: Command) -> Response {
    //= spec/console.md#access
    //# An action of a session that does not control the cell MUST be refused and change
    //# nothing.
    if !app.access.is_controller(session(headers)) {
        return error(
            StatusCode::FORBIDDEN,
            "this page watches: take control first (another session may control the cell)",
        );
    }
    match app.shared.submit(cmd).await {
        Ok(v) => Json(v).into_response(),
        Err(ActionError::Busy(m)) => error(StatusCode::CONFLICT, m),
        Err(ActionError::Invalid(m)) => error(StatusCode::BAD_REQUEST, m),
        Err(ActionError::Failed(m)) => error(StatusCode::INTERNAL_SERVER_ERROR, m),
    }
}

/// A JSON body; a malformed one is a 400 naming the problem.
type Body<T> = Result<Json<T>, axum::extract::rejection::JsonRejection>;

fn body<T>(b: Body<T>) -> Result<T, Response> {
    b.map(|Json(v)| v)
        .map_err(|e| error(StatusCode::BAD_REQUEST, e.body_text()))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightBody {
    on: bool,
    level: f64,
}

async fn light(State(app): State<App>, headers: HeaderMap, b: Body<LightBody>) -> Response {
    match body(b) {
        Ok(b) => {
            act(
                &app,
                &headers,
                Command::Light {
                    on: b.on,
                    level: b.level,
                },
            )
            .await
        }
        Err(r) => r,
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraBody {
    exposure_us: f64,
    gain_db: f64,
}

async fn camera(State(app): State<App>, headers: HeaderMap, b: Body<CameraBody>) -> Response {
    match body(b) {
        Ok(b) => {
            act(
                &app,
                &headers,
                Command::Camera {
                    exposure_us: b.exposure_us,
                    gain_db: b.gain_db,
                },
            )
            .await
        }
        Err(r) => r,
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ViewBody {
    view: View,
}

async fn view(State(app): State<App>, headers: HeaderMap, b: Body<ViewBody>) -> Response {
    match body(b) {
        Ok(b) => act(&app, &headers, Command::View(b.view)).await,
        Err(r) => r,
    }
}

async fn calibrate(State(app): State<App>, headers: HeaderMap) -> Response {
    act(&app, &headers, Command::Calibrate).await
}

async fn save_calibration(State(app): State<App>, headers: HeaderMap) -> Response {
    act(&app, &headers, Command::SaveCalibration).await
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HoleBody {
    id: u32,
}

async fn select_hole(State(app): State<App>, headers: HeaderMap, b: Body<HoleBody>) -> Response {
    match body(b) {
        Ok(b) => act(&app, &headers, Command::SelectHole(b.id)).await,
        Err(r) => r,
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfirmBody {
    confirm: bool,
}

async fn approach(State(app): State<App>, headers: HeaderMap, b: Body<ConfirmBody>) -> Response {
    match body(b) {
        //= spec/console.md#robot-motion
        //# A request that moves the robot MUST carry the operator's explicit confirmation.
        Ok(b) if b.confirm => act(&app, &headers, Command::Approach).await,
        Ok(_) => error(
            StatusCode::BAD_REQUEST,
            "a robot move needs the operator's confirmation (confirm: true)",
        ),
        Err(r) => r,
    }
}

async fn search(State(app): State<App>, headers: HeaderMap, b: Body<ConfirmBody>) -> Response {
    match body(b) {
        Ok(b) if b.confirm => act(&app, &headers, Command::Search).await,
        Ok(_) => error(
            StatusCode::BAD_REQUEST,
            "a robot move needs the operator's confirmation (confirm: true)",
        ),
        Err(r) => r,
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MeasureBody {
    mode: String,
    record: bool,
    #[serde(default)]
    confirm: bool,
}

async fn measure(State(app): State<App>, headers: HeaderMap, b: Body<MeasureBody>) -> Response {
    let b = match body(b) {
        Ok(b) => b,
        Err(r) => return r,
    };
    let iterative = match b.mode.as_str() {
        "iterative" => true,
        "non-iterative" => false,
        other => {
            return error(
                StatusCode::BAD_REQUEST,
                format!("mode {other:?}: iterative or non-iterative"),
            )
        }
    };
    if iterative && !b.confirm {
        return error(
            StatusCode::BAD_REQUEST,
            "the iterative measurement moves the robot: it needs the operator's confirmation \
             (confirm: true)",
        );
    }
    act(
        &app,
        &headers,
        Command::Measure {
            iterative,
            record: b.record,
        },
    )
    .await
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CompensateBody {
    model: TransformModel,
    outlier_mm: f64,
}

async fn compensate(
    State(app): State<App>,
    headers: HeaderMap,
    b: Body<CompensateBody>,
) -> Response {
    match body(b) {
        Ok(b) => {
            act(
                &app,
                &headers,
                Command::Compensate {
                    model: b.model,
                    outlier_mm: b.outlier_mm,
                },
            )
            .await
        }
        Err(r) => r,
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BudgetBody {
    trials: u64,
}

async fn budget(State(app): State<App>, headers: HeaderMap, b: Body<BudgetBody>) -> Response {
    match body(b) {
        Ok(b) => act(&app, &headers, Command::Budget { trials: b.trials }).await,
        Err(r) => r,
    }
}

async fn budget_file(State(app): State<App>, UrlPath(name): UrlPath<String>) -> Response {
    let ok = !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.');
    let mime = match name.rsplit('.').next() {
        Some("md") | Some("txt") => "text/plain; charset=utf-8",
        Some("svg") => "image/svg+xml",
        Some("json") => "application/json",
        _ => "",
    };
    if !ok || mime.is_empty() {
        return error(StatusCode::NOT_FOUND, format!("no report file {name:?}"));
    }
    let status = app.shared.status();
    let Some(dir) = status
        .budget
        .as_ref()
        .and_then(|b| b["report_dir"].as_str())
        .map(std::path::PathBuf::from)
    else {
        return error(StatusCode::NOT_FOUND, "no budget has been run");
    };
    match crate::input_file::read_bounded(&dir.join(&name), crate::input_file::DATA_LIMIT) {
        Ok(bytes) => (
            [
                (header::CONTENT_TYPE, mime),
                (
                    header::CONTENT_SECURITY_POLICY,
                    "default-src 'none'; style-src 'unsafe-inline'",
                ),
            ],
            bytes,
        )
            .into_response(),
        Err(e) => error(StatusCode::NOT_FOUND, format!("{name}: {e}")),
    }
}

async fn cancel(State(app): State<App>) -> Response {
    let running = app.shared.cancel();
    Json(json!({ "cancelling": running })).into_response()
}

async fn cell_get(State(app): State<App>) -> Response {
    let path = app.shared.cell_path.clone();
    let cell = match &path {
        Some(p) => CellFile::load(p),
        None => Ok(CellFile::default()),
    };
    match cell {
        Ok(c) => Json(json!({
            "path": path.map(|p| p.display().to_string()),
            "toml": c.to_toml(),
            "cell": c,
        }))
        .into_response(),
        Err(e) => error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CellBody {
    toml: String,
    save: bool,
}

async fn cell_post(State(app): State<App>, headers: HeaderMap, b: Body<CellBody>) -> Response {
    let b = match body(b) {
        Ok(b) => b,
        Err(r) => return r,
    };
    if !app.access.is_controller(session(&headers)) {
        return error(
            StatusCode::FORBIDDEN,
            "this page watches: take control first",
        );
    }
    //= spec/console.md#configuration
    //# A cell file with an invalid value MUST be refused with an error that names the key,
    //# and nothing saved.
    let cell = match CellFile::from_toml_str(&b.toml) {
        Ok(c) => c,
        Err(e) => {
            return (
                StatusCode::BAD_REQUEST,
                Json(json!({ "error": e.to_string(), "field": e.field_name() })),
            )
                .into_response()
        }
    };
    if !b.save {
        return Json(json!({ "valid": true })).into_response();
    }
    let path = app
        .shared
        .cell_path
        .clone()
        .unwrap_or_else(|| std::path::PathBuf::from("cell.toml"));
    if let Err(e) = cell.save(&path) {
        return error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string());
    }
    match app.shared.submit(Command::ApplyCell(Box::new(cell))).await {
        Ok(_) => Json(json!({ "saved": path.display().to_string() })).into_response(),
        Err(e) => error(StatusCode::CONFLICT, format!("saved, not applied: {e}")),
    }
}

#[derive(Deserialize)]
struct LiveQuery {
    #[allow(dead_code)]
    token: Option<String>,
}

async fn live(
    State(app): State<App>,
    Query(_q): Query<LiveQuery>,
    ws: WebSocketUpgrade,
) -> Response {
    let shared = app.shared.clone();
    ws.on_upgrade(move |socket| stream(socket, shared))
}

/// Sends the newest frame each time the cell thread publishes one: its overlay as a text
/// message, then the image as a PNG binary message. A slow page gets fewer frames; the cell
/// thread never waits for it.
async fn stream(mut socket: WebSocket, shared: Arc<Shared>) {
    let mut rx = shared.subscribe();
    loop {
        tokio::select! {
            changed = rx.changed() => {
                if changed.is_err() {
                    return;
                }
                let Some(frame) = rx.borrow_and_update().clone() else { continue };
                let img = frame.image.clone();
                let png = match tokio::task::spawn_blocking(move || encode_png_fast(&img)).await {
                    Ok(Ok(p)) => p,
                    _ => continue,
                };
                let meta = serde_json::to_string(&frame.overlay).unwrap_or_default();
                if socket.send(Message::Text(meta.into())).await.is_err()
                    || socket.send(Message::Binary(png.into())).await.is_err()
                {
                    return;
                }
            }
            msg = socket.recv() => {
                match msg {
                    Some(Ok(Message::Close(_))) | None | Some(Err(_)) => return,
                    _ => {}
                }
            }
        }
    }
}

/// An 8-bit PNG of the frame with fast compression (the live view's pace matters more than
/// its size on a local link).
pub fn encode_png_fast(img: &crate::image::GreyImage) -> Result<Vec<u8>, String> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    let mut out = Vec::new();
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Sub)
        .write_image(
            &img.to_u8(),
            img.width() as u32,
            img.height() as u32,
            image::ExtendedColorType::L8,
        )
        .map_err(|e| e.to_string())?;
    Ok(out)
}
