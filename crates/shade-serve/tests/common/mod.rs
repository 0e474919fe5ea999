//! Helpers of the preview server's tests: a scratch directory with a
//! `.shade` file, a server on a free port, raw HTTP requests.

#![allow(dead_code)]

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use shade_serve::{Options, Server, Source};

/// The test surface; `{base}` is replaced by a colour.
pub const SHADER: &str = "/// A plastic for the preview tests.
surface plastic(
    color base = color({base}) [[ label = \"Base\", widget = color ]],
    float q = 20.0 [[ min = 1, max = 200, label = \"Exponent\" ]],
    int finish = 1 [[ choices = [\"matte\", \"glossy\"], label = \"Finish\" ]],
    bool lit = true [[ label = \"Lit\" ]],
) {
    return phong(kd: lit ? base : base * 0.25, ks: finish == 1 ? 0.3 : 0.0, q: q);
}
";

/// The same with a syntax error on line 6 (a missing comma).
pub const BROKEN: &str = "/// A plastic for the preview tests.
surface plastic(
    color base = color(0.2, 0.4, 0.8) [[ label = \"Base\", widget = color ]],
    float q = 20.0 [[ min = 1, max = 200, label = \"Exponent\" ]],
) {
    return phong(kd: base ks: 0.3, q: q);
}
";

pub fn shader(base: &str) -> String {
    SHADER.replace("{base}", base)
}

/// A fresh directory under the system's temporary directory, removed on drop.
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(tag: &str) -> Scratch {
        let nanos =
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
        let dir = std::env::temp_dir().join(format!("shade-serve-{tag}-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        Scratch(std::fs::canonicalize(&dir).expect("real path"))
    }
    pub fn path(&self, rel: &str) -> PathBuf {
        self.0.join(rel)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes a file so that the watcher sees a change even within one
/// timestamp tick (the size or the time differs).
pub fn write(path: &Path, text: &str) {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).expect("write");
    std::fs::rename(&tmp, path).expect("rename");
}

/// The server's log, kept for assertions.
pub type Logged = Arc<Mutex<Vec<String>>>;

pub fn start(source: Source, size: (u32, u32), spp: u32) -> (Server, Logged) {
    let logged: Logged = Arc::new(Mutex::new(Vec::new()));
    let l = logged.clone();
    let mut options = Options::new(source);
    options.size = Some(size);
    options.spp = spp;
    options.poll = Duration::from_millis(50);
    let server =
        Server::start(options, Arc::new(move |m: &str| l.lock().unwrap().push(m.to_string()))).expect("server");
    (server, logged)
}

/// One raw request; the status code and the body. The connection may
/// stay open after the response (HTTP/1.1), so the body is read by its
/// `Content-Length` (to the end of the stream when it has none).
pub fn request(addr: SocketAddr, head: &str) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(20))).expect("timeout");
    s.write_all(head.as_bytes()).expect("send");
    let mut out = Vec::new();
    let mut buf = [0u8; 16384];
    let end = loop {
        if let Some(k) = out.windows(4).position(|w| w == b"\r\n\r\n") {
            break Some(k);
        }
        match s.read(&mut buf) {
            Ok(0) | Err(_) => break None,
            Ok(n) => out.extend_from_slice(&buf[..n]),
        }
    };
    let text = String::from_utf8_lossy(&out);
    let code = text.split(' ').nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    let Some(end) = end else { return (code, Vec::new()) };
    let length = text[..end].split("\r\n").find_map(|l| {
        let (k, v) = l.split_once(':')?;
        k.trim().eq_ignore_ascii_case("content-length").then(|| v.trim().parse::<usize>().ok())?
    });
    let mut body = out.split_off(end + 4);
    match length {
        Some(n) => {
            while body.len() < n {
                match s.read(&mut buf) {
                    Ok(0) | Err(_) => break,
                    Ok(k) => body.extend_from_slice(&buf[..k]),
                }
            }
            body.truncate(n);
        }
        None => {
            let _ = s.read_to_end(&mut body);
        }
    }
    (code, body)
}

/// A GET of `path` addressed to the server.
pub fn get(addr: SocketAddr, path: &str) -> (u16, Vec<u8>) {
    request(addr, &format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n\r\n", addr.port()))
}

/// Waits (up to a minute) until `f` holds.
pub fn wait_until(what: &str, mut f: impl FnMut() -> bool) {
    let deadline = Instant::now() + Duration::from_secs(60);
    while !f() {
        assert!(Instant::now() < deadline, "timed out waiting until {what}");
        std::thread::sleep(Duration::from_millis(30));
    }
}
