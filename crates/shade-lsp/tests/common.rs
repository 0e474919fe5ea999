//! A client that drives the server in memory with JSON-RPC messages.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use lsp_server::{Connection, Message, Notification, Request, RequestId, Response};
use serde_json::{Value, json};

const WAIT: Duration = Duration::from_secs(60);

pub struct Client {
    conn: Connection,
    handle: Option<std::thread::JoinHandle<Result<(), shade_lsp::Error>>>,
    next_id: i32,
    /// Notifications received while waiting for a response.
    pending: Vec<Notification>,
}

impl Client {
    /// Starts a server and initializes it, with `root` as the workspace folder.
    pub fn start(root: Option<&Path>) -> Client {
        let (server, conn) = Connection::memory();
        let handle = shade_lsp::spawn(server).expect("server thread");
        let mut c = Client { conn, handle: Some(handle), next_id: 0, pending: Vec::new() };
        let root_uri = root.map(uri);
        let result = c.request("initialize", json!({ "processId": null, "rootUri": root_uri, "capabilities": {} }));
        assert!(result["capabilities"]["hoverProvider"].as_bool().unwrap_or(false), "{result}");
        c.notify("initialized", json!({}));
        c
    }

    pub fn notify(&self, method: &str, params: Value) {
        self.conn.sender.send(Notification::new(method.into(), params).into()).expect("server alive");
    }

    /// Sends a request and returns its response, keeping notifications.
    pub fn request_raw(&mut self, method: &str, params: Value) -> Response {
        self.next_id += 1;
        let id = RequestId::from(self.next_id);
        self.conn.sender.send(Request::new(id.clone(), method.into(), params).into()).expect("server alive");
        loop {
            match self.conn.receiver.recv_timeout(WAIT).expect("a response in time") {
                Message::Response(r) if r.id == id => return r,
                Message::Response(_) => {}
                Message::Notification(n) => self.pending.push(n),
                Message::Request(_) => {}
            }
        }
    }

    /// The result of a request; fails the test on an error response.
    pub fn request(&mut self, method: &str, params: Value) -> Value {
        let r = self.request_raw(method, params.clone());
        match r.response_result {
            Ok(v) => v,
            Err(e) => panic!("{method} {params} failed: {e:?}"),
        }
    }

    /// The next diagnostics published for `uri`.
    pub fn diagnostics(&mut self, uri: &str) -> Vec<Value> {
        if let Some(i) = self.pending.iter().position(|n| is_for(n, uri)) {
            let n = self.pending.remove(i);
            return n.params["diagnostics"].as_array().cloned().unwrap_or_default();
        }
        loop {
            match self.conn.receiver.recv_timeout(WAIT).expect("diagnostics in time") {
                Message::Notification(n) if is_for(&n, uri) => {
                    return n.params["diagnostics"].as_array().cloned().unwrap_or_default();
                }
                Message::Notification(n) => self.pending.push(n),
                _ => {}
            }
        }
    }

    /// Forgets the notifications received so far.
    pub fn drain(&mut self) {
        self.pending.clear();
        while self.conn.receiver.try_recv().is_ok() {}
    }

    pub fn open(&mut self, path: &Path, text: &str) -> String {
        let u = uri(path);
        self.notify(
            "textDocument/didOpen",
            json!({ "textDocument": { "uri": u, "languageId": "shade", "version": 1, "text": text } }),
        );
        u
    }

    pub fn at(&mut self, method: &str, uri: &str, line: u32, character: u32) -> Value {
        self.request(
            method,
            json!({ "textDocument": { "uri": uri }, "position": { "line": line, "character": character } }),
        )
    }

    pub fn shutdown(mut self) {
        self.request("shutdown", Value::Null);
        self.notify("exit", Value::Null);
        let result = self.handle.take().expect("running").join().expect("server thread did not panic");
        assert!(result.is_ok(), "server ended with {:?}", result.err());
    }
}

fn is_for(n: &Notification, uri: &str) -> bool {
    n.method == "textDocument/publishDiagnostics" && n.params["uri"] == uri
}

pub fn uri(path: &Path) -> String {
    shade_lsp::uri::from_path(path).expect("a file URI").as_str().to_string()
}

/// Line and character (UTF-16) of the first occurrence of `needle`, plus `delta` bytes.
pub fn pos(text: &str, needle: &str, delta: usize) -> (u32, u32) {
    let at = text.find(needle).unwrap_or_else(|| panic!("`{needle}` not in the text")) + delta;
    let p = shade_lsp::text::LineIndex::new(text).position(at);
    (p.line, p.character)
}

/// A fresh, empty folder for one test's files; removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        static N: AtomicUsize = AtomicUsize::new(0);
        let n = N.fetch_add(1, Ordering::SeqCst);
        let dir = std::env::temp_dir().join(format!("shade-lsp-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        TempDir(std::fs::canonicalize(&dir).expect("temp dir path"))
    }
    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).expect("folder");
        }
        std::fs::write(&p, text).expect("write");
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("workspace root")
}
