//! The HTTP side of the server, over tiny_http: its threads read the
//! requests (persistent connections, `Expect: 100-continue`, chunked
//! bodies) and write the responses; this module checks each request's
//! Host header (DNS rebinding), bounds bodies and the requests answered at
//! once, and routes.
//!
//! Routes: `/` and the page's assets; `/api/events` (Server-Sent Events,
//! one `data:` line of status JSON per generation); `/api/status`;
//! `/api/plan` (the last good plan); `/api/view?yaw=&pitch=&zoom=` (the
//! buffer writes for a view); `POST /api/reference?...` (the reference
//! render of a view, compared with the page's image in the body);
//! `/api/reference/progress` (how far the reference render is, in tiles);
//! `/files/PATH` (a file the scene reads, inside its asset root). Anything
//! else is 404.

use std::io::{Read, Write};
use std::path::Component;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use serde_json::{Value, json};
use tiny_http::{Header, Request, Response, StatusCode};

use crate::build::{Built, base64};
use crate::view::View;
use crate::{Progress, Shared};

const INDEX_HTML: &str = include_str!("page/index.html");
const APP_JS: &str = include_str!("page/app.js");
const STYLE_CSS: &str = include_str!("page/style.css");

/// The largest request body read (the page's image for a comparison).
pub const MAX_BODY: usize = 256 * 1024 * 1024;
/// Requests answered at once (an open event stream is one); more get 503.
pub const MAX_REQUESTS: usize = 64;

/// Takes the requests tiny_http has read, one thread each, until the
/// server stops; then drops the tiny_http server, which closes the port.
pub(crate) fn serve_loop(server: tiny_http::Server, shared: Arc<Shared>) {
    while !shared.stop.load(Ordering::SeqCst) {
        let req = match server.recv_timeout(Duration::from_millis(50)) {
            Ok(Some(req)) => req,
            Ok(None) => continue,
            Err(_) => {
                std::thread::sleep(Duration::from_millis(15));
                continue;
            }
        };
        if shared.connections.load(Ordering::SeqCst) >= MAX_REQUESTS {
            let _ = req.respond(reply(503, "text/plain", "too many requests at once"));
            continue;
        }
        shared.connections.fetch_add(1, Ordering::SeqCst);
        let s = shared.clone();
        // A thread that cannot start drops the request: tiny_http answers 500.
        let spawned = std::thread::Builder::new().name("shade-serve-request".into()).spawn(move || {
            handle(req, &s);
            s.connections.fetch_sub(1, Ordering::SeqCst);
        });
        if spawned.is_err() {
            shared.connections.fetch_sub(1, Ordering::SeqCst);
        }
    }
    drop(server);
}

fn header(field: &str, value: &str) -> Header {
    Header::from_bytes(field.as_bytes(), value.as_bytes()).unwrap_or_else(|_| panic!("a valid header: {field}"))
}

type Reply = Response<std::io::Cursor<Vec<u8>>>;

/// A response with a body of known length (sent with `Content-Length`,
/// however long).
fn reply(code: u16, ty: &str, body: impl Into<Vec<u8>>) -> Reply {
    Response::from_data(body)
        .with_status_code(StatusCode(code))
        .with_header(header("Content-Type", ty))
        .with_header(header("Cache-Control", "no-store"))
        .with_header(header("X-Content-Type-Options", "nosniff"))
        .with_chunked_threshold(usize::MAX)
}

fn json_reply(v: &Value) -> Reply {
    reply(200, "application/json", v.to_string())
}

/// The Host header of a request, lower case; `None` when it has none or
/// more than one.
fn host_of(headers: &[Header]) -> Option<String> {
    let mut hosts = headers.iter().filter(|h| h.field.equiv("Host"));
    let host = hosts.next()?;
    if hosts.next().is_some() {
        return None;
    }
    Some(host.value.as_str().to_ascii_lowercase())
}

fn handle(mut req: Request, shared: &Shared) {
    if !host_of(req.headers()).is_some_and(|h| host_allowed(shared, &h)) {
        let _ =
            req.respond(reply(403, "text/plain", "this server answers only requests addressed to it (Host header)"));
        return;
    }
    if req.body_length().is_some_and(|n| n > MAX_BODY) {
        let _ = req.respond(reply(413, "text/plain", "request body too large"));
        return;
    }
    let mut body = Vec::new();
    // A chunked body has no length up front: read one byte past the bound.
    if req.as_reader().take(MAX_BODY as u64 + 1).read_to_end(&mut body).is_err() {
        return;
    }
    if body.len() > MAX_BODY {
        let _ = req.respond(reply(413, "text/plain", "request body too large"));
        return;
    }
    let method = req.method().as_str().to_string();
    let url = req.url().to_string();
    let (path, query) = url.split_once('?').unwrap_or((&url, ""));
    if method == "GET" && path == "/api/events" {
        events(req, shared);
        return;
    }
    let _ = req.respond(route(shared, &method, path, query, &body));
}

/// Whether a request's Host header names this server.
fn host_allowed(shared: &Shared, host: &str) -> bool {
    if shared.hosts.iter().any(|h| h == host) {
        return true;
    }
    let Some(port) = shared.any_address else { return false };
    is_address_with_port(host, port)
}

/// `192.168.1.5:8000` or `[fe80::1]:8000`: an IP address literal and `port`.
fn is_address_with_port(host: &str, port: u16) -> bool {
    host.parse::<std::net::SocketAddr>().is_ok_and(|a| a.port() == port)
}

fn not_built() -> Reply {
    reply(409, "application/json", r#"{"error":"the scene has not built yet"}"#)
}

fn route(shared: &Shared, method: &str, path: &str, query: &str, body: &[u8]) -> Reply {
    let get = method == "GET";
    match (method, path) {
        (_, "/") | (_, "/index.html") if get => reply(200, "text/html; charset=utf-8", INDEX_HTML),
        (_, "/app.js") if get => reply(200, "text/javascript; charset=utf-8", APP_JS),
        (_, "/style.css") if get => reply(200, "text/css; charset=utf-8", STYLE_CSS),
        (_, "/api/status") if get => json_reply(&status(shared)),
        (_, "/api/plan") if get => {
            let (g, good) = {
                let st = shared.lock();
                (st.good_generation, st.good.clone())
            };
            match good {
                Some(b) => reply(200, "application/json", format!("{{\"generation\":{g},\"plan\":{}}}", b.plan_json)),
                None => not_built(),
            }
        }
        (_, "/api/view") if get => match shared.lock().good.clone() {
            Some(b) => json_reply(&view_writes(&b, &View::from_query(query))),
            None => not_built(),
        },
        ("POST", "/api/reference") => match shared.lock().good.clone() {
            Some(b) => json_reply(&reference(&b, &View::from_query(query), body, shared)),
            None => not_built(),
        },
        (_, "/api/reference/progress") if get => json_reply(&progress(&shared.reference())),
        ("POST", "/api/write-params") => json_reply(&write_params(shared, body)),
        (_, p) if get && p.starts_with("/files/") => match file(shared, &p["/files/".len()..]) {
            Some((bytes, ty)) => reply(200, ty, bytes),
            None => reply(404, "text/plain", "not found"),
        },
        (m, _) if m != "GET" && m != "POST" => reply(405, "text/plain", "method not allowed"),
        _ => reply(404, "text/plain", "not found"),
    }
}

/// The status the page and the event stream show.
pub(crate) fn status(shared: &Shared) -> Value {
    let st = shared.lock();
    json!({
        "generation": st.generation,
        "good_generation": st.good_generation,
        "ok": st.error.is_none(),
        "compiles": shared.compiles.load(Ordering::SeqCst),
        "error": st.error.as_ref().map(|f| json!({ "text": f.text, "diagnostics": f.diagnostics })),
        "files": st.watched.iter().map(|(p, _)| p.display().to_string()).collect::<Vec<_>>(),
    })
}

/// The event stream: the status now, then again after every rebuild;
/// a comment every 10 s keeps it open; it ends (the chunked body's last
/// chunk) when the server stops. tiny_http writes the head; the body goes
/// out a chunk per event, flushed at once.
fn events(req: Request, shared: &Shared) {
    if *req.http_version() < (1, 1) {
        let _ = req.respond(reply(505, "text/plain", "the event stream needs HTTP/1.1"));
        return;
    }
    let version = req.http_version().clone();
    let head = Response::new(
        StatusCode(200),
        vec![header("Content-Type", "text/event-stream"), header("Cache-Control", "no-store")],
        std::io::empty(),
        None,
        None,
    );
    let mut w = req.into_writer();
    // No length: tiny_http sends `Transfer-Encoding: chunked` (the request's
    // TE header is not consulted) and, without a body, only the head.
    if head.raw_print(&mut w, version, &[], true, None).is_err() || w.flush().is_err() {
        return;
    }
    {
        let mut out = chunked_transfer::Encoder::with_flush_after_write(&mut w);
        let _ = stream_events(&mut out, shared);
    }
    let _ = w.flush();
}

fn stream_events<W: Write>(out: &mut chunked_transfer::Encoder<W>, shared: &Shared) -> std::io::Result<()> {
    let mut sent = None;
    let mut idle = Duration::ZERO;
    loop {
        if shared.stop.load(Ordering::SeqCst) {
            return Ok(());
        }
        let g = shared.lock().generation;
        if sent != Some(g) {
            out.write_all(format!("data: {}\n\n", status(shared)).as_bytes())?;
            sent = Some(g);
            idle = Duration::ZERO;
        } else if idle >= Duration::from_secs(10) {
            out.write_all(b": still here\n\n")?;
            idle = Duration::ZERO;
        }
        // The encoder sends a chunk per write; the connection's buffer
        // is flushed here.
        out.get_mut().flush()?;
        let st = shared.lock();
        let step = Duration::from_millis(250);
        let (st, _) = shared
            .changed
            .wait_timeout_while(st, step, |st| st.generation == g && !shared.stop.load(Ordering::SeqCst))
            .unwrap_or_else(|e| e.into_inner());
        drop(st);
        idle += step;
    }
}

/// The buffer writes for a view: the camera (casting stratum 0, which the
/// page moves on per frame) and the surfaces' `sh_scene` (the eye).
fn view_writes(b: &Built, view: &View) -> Value {
    let cam = view.camera(&b.camera, b.pivot);
    let Ok(scene) = b.scene.try_lock() else {
        return json!({ "busy": true });
    };
    let (w, h) = (b.plan.width, b.plan.height);
    let camera = shade_gpu::plan::camera_bytes(&scene, &cam, &b.opts, (w, h), b.plan.strata, 0, (0, 1));
    let mut writes = vec![json!({
        "group": shade_gpu::GROUP_RAYCAST,
        "binding": shade_gpu::plan::CAMERA_BINDING,
        "data": base64(&camera),
    })];
    if let Some((g, k)) = b.scene_binding {
        writes.push(json!({
            "group": g,
            "binding": k,
            "data": base64(&shade_gpu::plan::scene_bytes(&scene, &cam, &b.opts)),
        }));
    }
    json!({ "writes": writes })
}

/// A parameter value the page sets, as the constant of the parameter's type.
fn constant(ty: shade_ir::Type, value: &[f64]) -> Option<shade_ir::Constant> {
    use shade_ir::{Constant, Type};
    if value.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let first = value.first().copied().unwrap_or(0.0);
    Some(match ty {
        Type::Bool => Constant::Bool(first != 0.0),
        Type::Int => Constant::Int(first.round().clamp(i32::MIN as f64, i32::MAX as f64) as i32),
        Type::Wrap => Constant::Wrap(shade_ir::Wrap::from_code(first.round())),
        _ if value.len() == ty.width() => Constant::from_components(ty, value),
        _ => return None,
    })
}

/// How far the reference render is (`render` counts the renders started).
fn progress(p: &Progress) -> Value {
    json!({ "render": p.render, "done": p.done, "total": p.total, "running": p.running })
}

/// The reference renderer's image of a view (PNG, base64) with the page's
/// parameter values, and, when the request holds the page's image (per
/// pixel four little-endian f32: linear radiance and the object id,
/// base64), the GPU parity numbers against it. The body is JSON:
/// `{"image": "...", "params": [{"object": 0, "name": "gain", "value": [1.0]}]}`
/// (both optional).
fn reference(b: &Built, view: &View, body: &[u8], shared: &Shared) -> Value {
    let req: Value = if body.is_empty() {
        Value::Null
    } else {
        match serde_json::from_slice(body) {
            Ok(v) => v,
            Err(e) => return json!({ "error": format!("the request is not JSON: {e}") }),
        }
    };
    let cam = view.camera(&b.camera, b.pivot);
    let (w, h) = (b.plan.width, b.plan.height);
    let _one = shared.rendering.lock().unwrap_or_else(|e| e.into_inner());
    let Ok(mut scene) = b.scene.lock() else { return json!({ "error": "the scene is unavailable" }) };
    let saved = scene.camera;
    let saved_params: Vec<Vec<shade_ir::Constant>> = scene.objects.iter().map(|o| o.params.clone()).collect();
    scene.camera = cam;
    for p in req.get("params").and_then(Value::as_array).into_iter().flatten() {
        let k = p.get("object").and_then(Value::as_u64).unwrap_or(u64::MAX) as usize;
        let name = p.get("name").and_then(Value::as_str).unwrap_or("");
        let value: Vec<f64> =
            p.get("value").and_then(Value::as_array).into_iter().flatten().filter_map(Value::as_f64).collect();
        let Some(o) = scene.objects.get_mut(k) else { continue };
        let Some(i) = o.surface.tree().params.iter().position(|q| q.name == name) else { continue };
        if let Some(c) = constant(o.surface.tree().params[i].ty, &value)
            && i < o.params.len()
        {
            o.params[i] = c;
        }
    }
    let start = std::time::Instant::now();
    {
        let mut p = shared.reference();
        let render = p.render + 1;
        *p = Progress { render, done: 0, total: shade_render::render::tile_count(&scene, &b.opts), running: true };
    }
    // The hook that drives `shadec render`'s progress bar: one call per tile.
    let image = shade_render::render(&scene, &b.opts, &|n| shared.reference().done += n);
    shared.reference().running = false;
    let seconds = start.elapsed().as_secs_f64();
    let ids = shade_gpu::parity::cpu_object_ids(&scene, w, h, b.opts.spp);
    scene.camera = saved;
    for (o, p) in scene.objects.iter_mut().zip(saved_params) {
        o.params = p;
    }
    drop(scene);
    let body = req.get("image").and_then(Value::as_str).and_then(crate::build::unbase64).unwrap_or_default();
    (shared.log)(&format!("reference render of {w}x{h} at {} spp in {seconds:.2} s", b.opts.spp));
    let png = |img: image::RgbImage| -> String {
        let mut out = std::io::Cursor::new(Vec::new());
        let _ = image::DynamicImage::ImageRgb8(img).write_to(&mut out, image::ImageFormat::Png);
        base64(out.get_ref())
    };
    let mut v = json!({ "width": w, "height": h, "seconds": seconds, "png": png(image.to_srgb8()) });
    let floats = 4 * w as usize * h as usize;
    if body.len() == 4 * floats {
        let f: Vec<f32> = body.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        let page = shade_render::Image {
            width: w,
            height: h,
            pixels: f.chunks_exact(4).map(|p| [p[0], p[1], p[2]]).collect(),
        };
        let page_ids: Vec<i32> = f.chunks_exact(4).map(|p| p[3] as i32).collect();
        let d = shade_gpu::parity::compare(&page, &page_ids, &image, &ids);
        // The difference image: |page - reference| in 8-bit sRGB, times 8.
        let (qa, qb) = (page.to_srgb8(), image.to_srgb8());
        let diff = image::RgbImage::from_fn(w, h, |x, y| {
            let (a, b) = (qa.get_pixel(x, y).0, qb.get_pixel(x, y).0);
            image::Rgb([0, 1, 2].map(|c| ((a[c] as i32 - b[c] as i32).unsigned_abs() * 8).min(255) as u8))
        });
        let flip = shade_report::flip(qa.as_raw(), qb.as_raw(), w, h);
        v["parity"] = json!({
            "flip": flip,
            "pixels": d.pixels,
            "over": d.over,
            "over_share": d.over_share(),
            "max": d.max,
            "rms": d.rms,
            "silhouette": d.silhouette,
        });
        v["diff_png"] = json!(png(diff));
    } else if !body.is_empty() {
        v["error"] = json!(format!("the page's image has {} bytes, not {}", body.len(), 4 * floats));
    }
    v
}

/// Writes parameter values into the scene file (the one write the server
/// makes, only to that file, only when the page asks): each object's
/// `params` table gets the values, the rest of the file is kept as it is.
/// The body is `{"params": [{"object": 0, "name": "gain", "value": [1.0]}]}`.
fn write_params(shared: &Shared, body: &[u8]) -> Value {
    match try_write_params(shared, body) {
        Ok(v) => v,
        Err(e) => json!({ "error": e }),
    }
}

fn try_write_params(shared: &Shared, body: &[u8]) -> Result<Value, String> {
    let crate::Source::Scene(path) = &shared.options.source else {
        return Err("this preview has no scene file (a .shade file on the default scene); \
                    copy the values as --set arguments instead"
            .into());
    };
    let req: Value = serde_json::from_slice(body).map_err(|e| format!("the request is not JSON: {e}"))?;
    let b = shared.lock().good.clone().ok_or("the scene has not built yet")?;
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let mut doc: toml_edit::DocumentMut =
        text.parse().map_err(|e| format!("`{}` is not valid TOML now: {e}", path.display()))?;
    let objects = doc
        .get_mut("object")
        .and_then(|o| o.as_array_of_tables_mut())
        .ok_or("the scene file has no [[object]] tables")?;
    if objects.len() != b.objects {
        return Err(format!(
            "the scene file has {} [[object]] tables and the scene {} objects: reload the page",
            objects.len(),
            b.objects
        ));
    }
    let scene = b.scene.lock().map_err(|_| "the scene is unavailable")?;
    let mut written = 0;
    for p in req.get("params").and_then(Value::as_array).into_iter().flatten() {
        let k = p.get("object").and_then(Value::as_u64).unwrap_or(u64::MAX) as usize;
        let name = p.get("name").and_then(Value::as_str).unwrap_or("");
        let value: Vec<f64> =
            p.get("value").and_then(Value::as_array).into_iter().flatten().filter_map(Value::as_f64).collect();
        let o = scene.objects.get(k).ok_or_else(|| format!("no object {k}"))?;
        let info = o
            .surface
            .tree()
            .params
            .iter()
            .find(|q| q.name == name)
            .ok_or_else(|| format!("object {k} has no parameter `{name}`"))?;
        let c = constant(info.ty, &value).ok_or_else(|| format!("`{name}` cannot be {value:?}"))?;
        // Shortest text that reads back as the f32 the page used.
        let num = |x: f64| (x as f32).to_string().parse::<f64>().unwrap_or(x);
        let item: toml_edit::Value = match c {
            shade_ir::Constant::Bool(v) => v.into(),
            shade_ir::Constant::Int(v) => i64::from(v).into(),
            shade_ir::Constant::Wrap(w) => w.name().into(),
            shade_ir::Constant::Float(v) => num(v).into(),
            _ => value.iter().map(|x| num(*x)).collect::<toml_edit::Array>().into(),
        };
        let table = objects.get_mut(k).ok_or_else(|| format!("no object {k}"))?;
        let params = table
            .entry("params")
            .or_insert_with(toml_edit::table)
            .as_table_like_mut()
            .ok_or("an object's `params` is not a table")?;
        params.insert(name, toml_edit::value(item));
        written += 1;
    }
    drop(scene);
    // The scene file is the one input this write may replace.
    shade_write::write_atomically(path, doc.to_string().as_bytes(), &[])?;
    (shared.log)(&format!("wrote {written} parameter values into {}", path.display()));
    Ok(json!({ "written": written }))
}

/// Percent-decodes a URL path; `None` for a bad escape or a NUL.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    if out.contains(&0) {
        return None;
    }
    String::from_utf8(out).ok()
}

/// A file the scene reads, by its path relative to the asset root: only
/// relative paths without `..`, resolved through the sandbox (symbolic
/// links out of the root are refused), and only files the scene read.
fn file(shared: &Shared, raw: &str) -> Option<(Vec<u8>, &'static str)> {
    let rel = percent_decode(raw)?;
    let p = std::path::Path::new(&rel);
    if rel.is_empty() || rel.contains('\\') || p.components().any(|c| !matches!(c, Component::Normal(_))) {
        return None;
    }
    let b = shared.lock().good.clone()?;
    let sandbox = shade_check::Sandbox::new(&b.root);
    let real = sandbox.resolve(&b.root, &rel).ok()?;
    if !b.files.iter().any(|f| std::fs::canonicalize(f).is_ok_and(|f| f == real)) {
        return None;
    }
    let meta = std::fs::metadata(&real).ok()?;
    if !meta.is_file() || meta.len() > MAX_BODY as u64 {
        return None;
    }
    let ty = match real.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => "image/png",
        Some("jpg" | "jpeg") => "image/jpeg",
        _ => "text/plain; charset=utf-8",
    };
    Some((std::fs::read(&real).ok()?, ty))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%2Fb%2e%2E").as_deref(), Some("a/b.."));
        assert_eq!(percent_decode("%zz"), None);
        assert_eq!(percent_decode("%00"), None);
        assert_eq!(percent_decode("%2"), None);
    }

    #[test]
    fn address_literals() {
        assert!(is_address_with_port("192.168.1.5:8000", 8000));
        assert!(is_address_with_port("[fe80::1]:8000", 8000));
        assert!(!is_address_with_port("192.168.1.5:8001", 8000));
        assert!(!is_address_with_port("evil.example:8000", 8000));
        assert!(!is_address_with_port("192.168.1.5", 8000));
    }

    #[test]
    fn one_host_header() {
        let h = |f: &str, v: &str| header(f, v);
        assert_eq!(host_of(&[h("Host", "LocalHost:80"), h("Accept", "*/*")]).as_deref(), Some("localhost:80"));
        assert_eq!(host_of(&[h("host", "127.0.0.1:80")]).as_deref(), Some("127.0.0.1:80"));
        assert_eq!(host_of(&[h("Host", "a"), h("Host", "b")]), None);
        assert_eq!(host_of(&[h("Accept", "*/*")]), None);
    }
}
