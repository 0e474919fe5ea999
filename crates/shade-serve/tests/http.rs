//! The preview server without a browser: what it serves, what it refuses
//! (traversal, symbolic links out, foreign Host headers), rebuilds on
//! change, diagnostics of a bad edit, and a clean shutdown.

mod common;

use common::*;
use serde_json::Value;
use shade_serve::Source;

fn status(addr: std::net::SocketAddr) -> Value {
    let (code, body) = get(addr, "/api/status");
    assert_eq!(code, 200);
    serde_json::from_slice(&body).expect("status JSON")
}

#[test]
fn serves_the_page_the_plan_and_the_scene_files_only() {
    let dir = Scratch::new("files");
    let f = dir.path("plastic.shade");
    write(&f, &shader("0.8, 0.3, 0.2"));
    std::fs::write(dir.path("other.shade"), "not read by the scene").expect("write");
    let outside = Scratch::new("outside");
    std::fs::write(outside.path("secret.txt"), "secret").expect("write");
    std::os::unix::fs::symlink(outside.path("secret.txt"), dir.path("link.shade")).expect("symlink");
    let (server, _) = start(Source::Shader(f.clone()), (16, 16), 1);
    let addr = server.addr();

    let (code, body) = get(addr, "/");
    assert_eq!(code, 200);
    assert!(String::from_utf8_lossy(&body).contains("/app.js"));
    assert_eq!(get(addr, "/app.js").0, 200);
    let (code, body) = get(addr, "/api/plan");
    assert_eq!(code, 200);
    let plan: Value = serde_json::from_slice(&body).expect("plan JSON");
    assert!(plan["plan"]["wgsl"].as_str().is_some_and(|w| w.contains("fn rc_main")));
    assert_eq!(plan["plan"]["width"], 16);
    let params = &plan["plan"]["objects"][0]["parameters"];
    assert_eq!(params[0]["name"], "base");
    assert_eq!(params[0]["meta"]["label"], "Base");
    assert_eq!(params[1]["meta"]["max"], 200.0);
    // Both objects' blocks in one buffer, at their offsets.
    let blocks: Vec<&Value> = (0..2).map(|k| &plan["plan"]["objects"][k]["params"]).collect();
    assert_eq!(blocks[0]["binding"], blocks[1]["binding"], "{blocks:?}");
    assert_eq!(blocks[0]["offset"], 0);
    assert!(blocks[1]["offset"].as_u64().is_some_and(|o| o > 0 && o % 16 == 0), "{blocks:?}");

    // The reference render's progress: none yet, then every tile of one render.
    let progress = || serde_json::from_slice::<Value>(&get(addr, "/api/reference/progress").1).expect("JSON");
    assert_eq!(progress(), serde_json::json!({ "render": 0, "done": 0, "total": 0, "running": false }));
    let post = format!("POST /api/reference HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Length: 0\r\n\r\n", addr.port());
    let (code, body) = request(addr, &post);
    assert_eq!(code, 200, "{}", String::from_utf8_lossy(&body));
    assert_eq!(progress(), serde_json::json!({ "render": 1, "done": 1, "total": 1, "running": false }));

    // A file the scene reads, by its path under the root.
    let (code, body) = get(addr, "/files/plastic.shade");
    assert_eq!(code, 200);
    assert!(String::from_utf8_lossy(&body).contains("surface plastic"));
    // Everything else is 404: files the scene does not read, traversal,
    // encoded traversal, absolute paths, symbolic links out.
    for path in [
        "/files/other.shade",
        "/files/../plastic.shade",
        "/files/%2e%2e/plastic.shade",
        "/files/%2E%2E%2Fplastic.shade",
        "/files/./plastic.shade",
        "/files//etc/passwd",
        "/files/%2Fetc%2Fpasswd",
        "/files/link.shade",
        "/files/plastic.shade%00",
        "/files/%zz",
        "/../../etc/passwd",
        "/nothing",
    ] {
        assert_eq!(get(addr, path).0, 404, "{path}");
    }
    server.shutdown();
}

#[test]
fn refuses_foreign_host_headers() {
    let dir = Scratch::new("host");
    let f = dir.path("plastic.shade");
    write(&f, &shader("0.8, 0.3, 0.2"));
    let (server, _) = start(Source::Shader(f), (8, 8), 1);
    let addr = server.addr();
    let port = addr.port();
    for host in [format!("127.0.0.1:{port}"), format!("localhost:{port}"), format!("LOCALHOST:{port}")] {
        let (code, _) = request(addr, &format!("GET /api/status HTTP/1.1\r\nHost: {host}\r\n\r\n"));
        assert_eq!(code, 200, "{host}");
    }
    for head in [
        format!("GET /api/status HTTP/1.1\r\nHost: evil.example:{port}\r\n\r\n"),
        format!("GET /api/status HTTP/1.1\r\nHost: evil.example\r\n\r\n"),
        format!("GET /api/plan HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n\r\n", port.wrapping_add(1)),
        "GET /api/status HTTP/1.1\r\n\r\n".to_string(),
        format!("GET /api/status HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nHost: evil.example\r\n\r\n"),
    ] {
        let (code, _) = request(addr, &head);
        assert!(code == 403 || code == 400, "{head:?} gave {code}");
    }
    assert_eq!(request(addr, "garbage\r\n\r\n").0, 400);
    server.shutdown();
}

#[test]
fn rebuilds_on_change_and_reports_a_bad_edit() {
    let dir = Scratch::new("watch");
    let f = dir.path("plastic.shade");
    write(&f, &shader("0.8, 0.3, 0.2"));
    let (server, _) = start(Source::Shader(f.clone()), (8, 8), 1);
    let addr = server.addr();
    let s = status(addr);
    assert_eq!(s["ok"], true);
    let g0 = s["generation"].as_u64().expect("generation");
    assert_eq!(server.compiles(), 1);

    write(&f, BROKEN);
    wait_until("the bad edit is seen", || status(addr)["generation"].as_u64() > Some(g0));
    let s = status(addr);
    assert_eq!(s["ok"], false);
    let text = s["error"]["text"].as_str().expect("text");
    assert!(text.contains("plastic.shade:6:"), "the diagnostic names line 6:\n{text}");
    assert!(text.contains("error"), "{text}");
    let d = &s["error"]["diagnostics"][0];
    assert_eq!(d["line"], 6, "{d}");
    // The last good plan is still served.
    let (code, body) = get(addr, "/api/plan");
    assert_eq!(code, 200);
    let plan: Value = serde_json::from_slice(&body).expect("plan");
    assert_eq!(plan["generation"].as_u64(), Some(g0));

    write(&f, &shader("0.2, 0.8, 0.3"));
    wait_until("the fix is seen", || status(addr)["ok"] == true);
    let s = status(addr);
    assert_eq!(s["good_generation"].as_u64(), Some(g0 + 2));
    let (_, body) = get(addr, "/api/plan");
    let plan: Value = serde_json::from_slice(&body).expect("plan");
    let green = plan["plan"]["objects"][0]["parameters"][0]["value"][1].as_f64().expect("base.y");
    assert!((green - 0.8).abs() < 1e-6, "the fixed file's colour is served: {green}");
    assert_eq!(server.compiles(), 3);
    server.shutdown();
}

#[test]
fn a_missing_file_is_an_error_and_shutdown_closes_the_port() {
    let dir = Scratch::new("missing");
    let err = shade_serve::Server::start(
        shade_serve::Options::new(Source::Shader(dir.path("nope.shade"))),
        std::sync::Arc::new(|_: &str| {}),
    )
    .err()
    .expect("refused");
    assert!(err.contains("nope.shade"), "{err}");

    let f = dir.path("plastic.shade");
    write(&f, &shader("0.8, 0.3, 0.2"));
    let (server, _) = start(Source::Shader(f), (8, 8), 1);
    let addr = server.addr();
    // An open event stream does not hold the shutdown up.
    let mut events = std::net::TcpStream::connect(addr).expect("connect");
    use std::io::{Read, Write};
    events
        .write_all(format!("GET /api/events HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n\r\n", addr.port()).as_bytes())
        .expect("send");
    let mut first = [0u8; 64];
    let n = events.read(&mut first).expect("first bytes");
    assert!(String::from_utf8_lossy(&first[..n]).contains("200 OK"));
    let t = std::time::Instant::now();
    server.shutdown();
    assert!(t.elapsed() < std::time::Duration::from_secs(3), "shutdown took {:?}", t.elapsed());
    assert!(std::net::TcpStream::connect(addr).is_err(), "the port is closed after shutdown");
}

/// The plan's bytes of the binding labelled `label`, as served.
fn binding(addr: std::net::SocketAddr, label: &str) -> (u64, Value) {
    let (_, body) = get(addr, "/api/plan");
    let plan: Value = serde_json::from_slice(&body).expect("plan");
    let b = plan["plan"]["bindings"]
        .as_array()
        .expect("bindings")
        .iter()
        .find(|b| b["label"].as_str().is_some_and(|l| l.starts_with(label)))
        .cloned()
        .unwrap_or(Value::Null);
    (plan["generation"].as_u64().unwrap_or(0), b)
}

fn png(path: &std::path::Path, rgb: [u8; 3]) {
    let img = image::RgbImage::from_pixel(4, 4, image::Rgb(rgb));
    let tmp = path.with_extension("tmp.png");
    img.save(&tmp).expect("png");
    std::fs::rename(&tmp, path).expect("rename");
}

#[test]
fn an_edited_import_or_texture_rebuilds() {
    let dir = Scratch::new("imports");
    write(&dir.path("lib.shade"), "float tint() {\n    return 0.5;\n}\n");
    png(&dir.path("t.png"), [200, 30, 30]);
    let f = dir.path("main.shade");
    write(
        &f,
        "import \"lib.shade\";\nsurface textured(texture albedo = \"t.png\") {\n    return phong(kd: sample(albedo, uv) * tint(), ks: 0.1, q: 8.0);\n}\n",
    );
    let (server, _) = start(Source::Shader(f), (8, 8), 1);
    let addr = server.addr();
    let s = status(addr);
    assert_eq!(s["ok"], true, "{s}");
    let files: Vec<String> =
        s["files"].as_array().unwrap().iter().filter_map(|p| p.as_str().map(str::to_string)).collect();
    assert!(files.iter().any(|p| p.ends_with("lib.shade")) && files.iter().any(|p| p.ends_with("t.png")), "{files:?}");
    let (g0, tex0) = binding(addr, "texture_");
    assert_eq!(tex0["kind"], "texture");
    let (_, body) = get(addr, "/api/plan");
    let wgsl0 = serde_json::from_slice::<Value>(&body).unwrap()["plan"]["wgsl"].as_str().unwrap().to_string();

    // The imported file: a new module.
    write(&dir.path("lib.shade"), "float tint() {\n    return 0.25;\n}\n");
    wait_until("the import's edit is built", || binding(addr, "texture_").0 > g0);
    let (g1, _) = binding(addr, "texture_");
    let (_, body) = get(addr, "/api/plan");
    let wgsl1 = serde_json::from_slice::<Value>(&body).unwrap()["plan"]["wgsl"].as_str().unwrap().to_string();
    assert_ne!(wgsl0, wgsl1, "the import's new constant reaches the WGSL");

    // The texture: new texels.
    png(&dir.path("t.png"), [30, 200, 30]);
    wait_until("the texture's edit is built", || binding(addr, "texture_").0 > g1);
    let (_, tex1) = binding(addr, "texture_");
    assert_ne!(tex0["levels"][0]["data"], tex1["levels"][0]["data"], "the new texels are served");
    server.shutdown();
}

#[test]
fn on_every_interface_address_literals_are_accepted_and_names_refused() {
    let dir = Scratch::new("any");
    let f = dir.path("plastic.shade");
    write(&f, &shader("0.8, 0.3, 0.2"));
    let mut options = shade_serve::Options::new(Source::Shader(f));
    options.host = std::net::IpAddr::from([0, 0, 0, 0]);
    options.size = Some((8, 8));
    options.spp = 1;
    let server = shade_serve::Server::start(options, std::sync::Arc::new(|_: &str| {})).expect("server");
    let port = server.addr().port();
    let addr = std::net::SocketAddr::from(([127, 0, 0, 1], port));
    for (host, ok) in [
        (format!("127.0.0.1:{port}"), true),
        (format!("10.1.2.3:{port}"), true),
        (format!("evil.example:{port}"), false),
        (format!("10.1.2.3:{}", port.wrapping_add(1)), false),
    ] {
        let (code, _) = request(addr, &format!("GET /api/status HTTP/1.1\r\nHost: {host}\r\n\r\n"));
        assert_eq!(code == 200, ok, "{host}: {code}");
    }
    server.shutdown();
}

#[test]
fn parameters_are_written_into_the_scene_file_only_when_asked() {
    let dir = Scratch::new("write");
    write(&dir.path("plastic.shade"), &shader("0.8, 0.3, 0.2"));
    let scene = dir.path("scene.toml");
    let text = "# a comment that stays\n[camera]\nposition = [0.0, 1.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40\nresolution = [8, 8]\n\n\
                [[light]]\nposition = [2.0, 4.0, 3.0]\nintensity = 30.0\n\n\
                [[object]]\nshape = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nshader = \"plastic.shade\"\n\
                [object.params]\nq = 10.0\n\n\
                [[object]]\nshape = \"sphere\"\ncenter = [2.0, 0.0, 0.0]\nradius = 0.5\nshader = \"plastic.shade\"\n";
    write(&scene, text);
    let (server, _) = start(Source::Scene(scene.clone()), (8, 8), 1);
    let addr = server.addr();
    assert_eq!(status(addr)["ok"], true, "{}", status(addr));
    let post = |body: &str| {
        let (code, out) = request(
            addr,
            &format!(
                "POST /api/write-params HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Length: {}\r\n\r\n{body}",
                addr.port(),
                body.len()
            ),
        );
        assert_eq!(code, 200);
        serde_json::from_slice::<Value>(&out).expect("JSON")
    };
    // A bad request changes nothing.
    let v = post(r#"{"params": [{"object": 0, "name": "nope", "value": [1]}]}"#);
    assert!(v["error"].as_str().is_some_and(|e| e.contains("nope")), "{v}");
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), text);
    // Values go into each object's params table; the rest of the file stays.
    let v = post(
        r#"{"params": [{"object": 0, "name": "q", "value": [42.5]}, {"object": 1, "name": "base", "value": [0.25, 0.5, 1.0]}]}"#,
    );
    assert_eq!(v["written"], 2, "{v}");
    let now = std::fs::read_to_string(&scene).unwrap();
    assert!(now.starts_with("# a comment that stays\n"), "{now}");
    assert!(now.contains("q = 42.5"), "{now}");
    assert!(now.contains("base = [0.25, 0.5, 1.0]"), "{now}");
    // And the server builds from the file it wrote.
    wait_until("the written values are built", || {
        let (_, body) = get(addr, "/api/plan");
        let plan: Value = serde_json::from_slice(&body).unwrap_or(Value::Null);
        plan["plan"]["objects"][0]["parameters"][1]["value"][0].as_f64() == Some(42.5)
    });
    server.shutdown();

    // A .shade file on the default scene has no scene file to write.
    let (server, _) = start(Source::Shader(dir.path("plastic.shade")), (8, 8), 1);
    let addr = server.addr();
    let body = r#"{"params": []}"#;
    let (_, out) = request(
        addr,
        &format!(
            "POST /api/write-params HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Length: {}\r\n\r\n{body}",
            addr.port(),
            body.len()
        ),
    );
    let v: Value = serde_json::from_slice(&out).expect("JSON");
    assert!(v["error"].as_str().is_some_and(|e| e.contains("--set")), "{v}");
    server.shutdown();
}

#[test]
fn an_edit_in_place_rebuilds_and_other_files_do_not() {
    let dir = Scratch::new("inplace");
    let f = dir.path("plastic.shade");
    write(&f, &shader("0.8, 0.3, 0.2"));
    let (server, _) = start(Source::Shader(f.clone()), (8, 8), 1);
    let addr = server.addr();
    let g0 = status(addr)["generation"].as_u64().expect("generation");
    // A file in the same directory that the scene does not read.
    std::fs::write(dir.path("notes.txt"), "not read").expect("write");
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert_eq!(server.compiles(), 1, "a file the scene does not read changed");
    // Written over in place (no rename), a longer text.
    std::fs::write(&f, shader("0.25, 0.75, 0.125")).expect("write");
    wait_until("the edit in place is built", || status(addr)["generation"].as_u64() > Some(g0));
    assert_eq!(status(addr)["ok"], true);
    server.shutdown();
}
