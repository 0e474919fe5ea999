//! A small HTTP/1.1 server: one thread per connection, one request per
//! connection (`Connection: close`), bounded heads and bodies, and a
//! Host header check on every request (DNS rebinding).
//!
//! Routes: `/` and the page's assets; `/api/events` (Server-Sent Events,
//! one `data:` line of status JSON per generation); `/api/status`;
//! `/api/plan` (the last good plan); `/api/view?yaw=&pitch=&zoom=` (the
//! buffer writes for a view); `POST /api/reference?...` (the reference
//! render of a view, compared with the page's image in the body);
//! `/files/PATH` (a file the scene reads, inside its asset root). Anything
//! else is 404.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::Component;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use serde_json::{Value, json};

use crate::Shared;
use crate::build::{Built, base64};
use crate::view::View;

const INDEX_HTML: &str = include_str!("page/index.html");
const APP_JS: &str = include_str!("page/app.js");
const STYLE_CSS: &str = include_str!("page/style.css");

/// The longest request head read.
const MAX_HEAD: usize = 16 * 1024;
/// The largest request body read (the page's image for a comparison).
const MAX_BODY: usize = 256 * 1024 * 1024;
/// Connections answered at once; more wait in the listen queue.
const MAX_CONNECTIONS: usize = 64;

pub(crate) fn accept_loop(listener: TcpListener, shared: Arc<Shared>) {
    while !shared.stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((stream, _)) => {
                if shared.connections.load(Ordering::SeqCst) >= MAX_CONNECTIONS {
                    let mut s = stream;
                    let _ = respond(&mut s, 503, "text/plain", b"too many connections");
                    continue;
                }
                shared.connections.fetch_add(1, Ordering::SeqCst);
                let s = shared.clone();
                let spawned = std::thread::Builder::new().name("shade-serve-conn".into()).spawn(move || {
                    handle(stream, &s);
                    s.connections.fetch_sub(1, Ordering::SeqCst);
                });
                if spawned.is_err() {
                    shared.connections.fetch_sub(1, Ordering::SeqCst);
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => std::thread::sleep(Duration::from_millis(15)),
            Err(_) => std::thread::sleep(Duration::from_millis(15)),
        }
    }
}

struct Request {
    method: String,
    path: String,
    query: String,
    host: Option<String>,
    content_length: usize,
}

fn parse_head(head: &str) -> Option<Request> {
    let mut lines = head.split("\r\n");
    let mut first = lines.next()?.split(' ');
    let method = first.next()?.to_string();
    let target = first.next()?;
    if !first.next()?.starts_with("HTTP/1.") {
        return None;
    }
    let (path, query) = target.split_once('?').unwrap_or((target, ""));
    let mut host = None;
    let mut content_length = 0;
    for l in lines {
        let Some((k, v)) = l.split_once(':') else { continue };
        let v = v.trim();
        if k.eq_ignore_ascii_case("host") {
            if host.is_some() {
                return None; // two Host headers
            }
            host = Some(v.to_ascii_lowercase());
        } else if k.eq_ignore_ascii_case("content-length") {
            content_length = v.parse().ok()?;
        }
    }
    Some(Request { method, path: path.to_string(), query: query.to_string(), host, content_length })
}

fn handle(mut s: TcpStream, shared: &Shared) {
    let _ = s.set_nonblocking(false);
    let _ = s.set_read_timeout(Some(Duration::from_secs(10)));
    let _ = s.set_write_timeout(Some(Duration::from_secs(30)));
    let mut head = Vec::new();
    let mut buf = [0u8; 4096];
    let end = loop {
        if let Some(k) = head.windows(4).position(|w| w == b"\r\n\r\n") {
            break k;
        }
        if head.len() > MAX_HEAD {
            let _ = respond(&mut s, 431, "text/plain", b"request head too large");
            return;
        }
        match s.read(&mut buf) {
            Ok(0) | Err(_) => return,
            Ok(n) => head.extend_from_slice(&buf[..n]),
        }
    };
    let mut body = head.split_off(end + 4);
    let Some(req) = std::str::from_utf8(&head[..end]).ok().and_then(parse_head) else {
        let _ = respond(&mut s, 400, "text/plain", b"bad request");
        return;
    };
    if !req.host.as_ref().is_some_and(|h| host_allowed(shared, h)) {
        let _ = respond(&mut s, 403, "text/plain", b"this server answers only requests addressed to it (Host header)");
        return;
    }
    if req.content_length > MAX_BODY {
        let _ = respond(&mut s, 413, "text/plain", b"request body too large");
        return;
    }
    while body.len() < req.content_length {
        match s.read(&mut buf) {
            Ok(0) | Err(_) => return,
            Ok(n) => body.extend_from_slice(&buf[..n]),
        }
    }
    body.truncate(req.content_length);
    let _ = route(&mut s, shared, &req, &body);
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

fn route(s: &mut TcpStream, shared: &Shared, req: &Request, body: &[u8]) -> std::io::Result<()> {
    let get = req.method == "GET";
    match (req.method.as_str(), req.path.as_str()) {
        (_, "/") | (_, "/index.html") if get => respond(s, 200, "text/html; charset=utf-8", INDEX_HTML.as_bytes()),
        (_, "/app.js") if get => respond(s, 200, "text/javascript; charset=utf-8", APP_JS.as_bytes()),
        (_, "/style.css") if get => respond(s, 200, "text/css; charset=utf-8", STYLE_CSS.as_bytes()),
        (_, "/api/events") if get => events(s, shared),
        (_, "/api/status") if get => json_response(s, &status(shared)),
        (_, "/api/plan") if get => {
            let (g, good) = {
                let st = shared.lock();
                (st.good_generation, st.good.clone())
            };
            match good {
                Some(b) => {
                    let text = format!("{{\"generation\":{g},\"plan\":{}}}", b.plan_json);
                    respond(s, 200, "application/json", text.as_bytes())
                }
                None => respond(s, 409, "application/json", br#"{"error":"the scene has not built yet"}"#),
            }
        }
        (_, "/api/view") if get => match shared.lock().good.clone() {
            Some(b) => json_response(s, &view_writes(&b, &View::from_query(&req.query))),
            None => respond(s, 409, "application/json", br#"{"error":"the scene has not built yet"}"#),
        },
        ("POST", "/api/reference") => match shared.lock().good.clone() {
            Some(b) => {
                let v = reference(&b, &View::from_query(&req.query), body, shared);
                json_response(s, &v)
            }
            None => respond(s, 409, "application/json", br#"{"error":"the scene has not built yet"}"#),
        },
        ("POST", "/api/write-params") => json_response(s, &write_params(shared, body)),
        (_, p) if get && p.starts_with("/files/") => match file(shared, &p["/files/".len()..]) {
            Some((bytes, ty)) => respond(s, 200, ty, &bytes),
            None => respond(s, 404, "text/plain", b"not found"),
        },
        (m, _) if m != "GET" && m != "POST" => respond(s, 405, "text/plain", b"method not allowed"),
        _ => respond(s, 404, "text/plain", b"not found"),
    }
}

fn respond(s: &mut TcpStream, code: u16, ty: &str, body: &[u8]) -> std::io::Result<()> {
    let reason = match code {
        200 => "OK",
        400 => "Bad Request",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        409 => "Conflict",
        413 => "Payload Too Large",
        431 => "Request Header Fields Too Large",
        503 => "Service Unavailable",
        _ => "Error",
    };
    let head = format!(
        "HTTP/1.1 {code} {reason}\r\nContent-Type: {ty}\r\nContent-Length: {}\r\nCache-Control: no-store\r\n\
         X-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    s.write_all(head.as_bytes())?;
    s.write_all(body)?;
    s.flush()
}

fn json_response(s: &mut TcpStream, v: &Value) -> std::io::Result<()> {
    respond(s, 200, "application/json", v.to_string().as_bytes())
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
/// a comment every 10 s keeps it open; it ends when the server stops.
fn events(s: &mut TcpStream, shared: &Shared) -> std::io::Result<()> {
    s.write_all(
        b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
    )?;
    let mut sent = None;
    let mut idle = Duration::ZERO;
    loop {
        if shared.stop.load(Ordering::SeqCst) {
            return Ok(());
        }
        let g = shared.lock().generation;
        if sent != Some(g) {
            let text = format!("data: {}\n\n", status(shared));
            s.write_all(text.as_bytes())?;
            s.flush()?;
            sent = Some(g);
            idle = Duration::ZERO;
        } else if idle >= Duration::from_secs(10) {
            s.write_all(b": still here\n\n")?;
            s.flush()?;
            idle = Duration::ZERO;
        }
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
        _ if value.len() == ty.width() => Constant::from_components(ty, value),
        _ => return None,
    })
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
    let image = shade_render::render(&scene, &b.opts, &|_| {});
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
        return Err("this preview has no scene file (a .shade file on the default scene);                     copy the values as --set arguments instead"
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
    let tmp = path.with_extension("toml.shadec-tmp");
    std::fs::write(&tmp, doc.to_string()).map_err(|e| format!("cannot write `{}`: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot replace `{}`: {e}", path.display())
    })?;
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
    fn heads() {
        let r = parse_head("GET /api/view?yaw=1 HTTP/1.1\r\nHost: 127.0.0.1:80\r\nContent-Length: 3").expect("parses");
        assert_eq!((r.method.as_str(), r.path.as_str(), r.query.as_str()), ("GET", "/api/view", "yaw=1"));
        assert_eq!(r.host.as_deref(), Some("127.0.0.1:80"));
        assert_eq!(r.content_length, 3);
        assert!(parse_head("GET / HTTP/1.1\r\nHost: a\r\nHost: b").is_none());
        assert!(parse_head("GET /").is_none());
    }
}
