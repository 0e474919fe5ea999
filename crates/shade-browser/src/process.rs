//! The browser process, its DevTools pipe, and the page server.

use std::fs::File;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::os::fd::{FromRawFd, RawFd};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// The command line switches the browser is started with (besides the
/// profile directory and the pipe).
pub const SWITCHES: &[&str] = &[
    "--headless=new",
    "--no-sandbox",
    "--enable-unsafe-webgpu",
    "--disable-gpu-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
    "--disable-extensions",
    "--mute-audio",
];

fn pipe() -> std::io::Result<(RawFd, RawFd)> {
    let mut fds = [0 as libc::c_int; 2];
    // SAFETY: `fds` is a valid array of two ints.
    if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok((fds[0], fds[1]))
}

fn close(fd: RawFd) {
    // SAFETY: closing a descriptor this module created and owns.
    unsafe {
        libc::close(fd);
    }
}

/// A fresh, private directory under the system's temporary directory.
pub fn fresh_dir() -> std::io::Result<PathBuf> {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
    for k in 0..100u32 {
        let dir = std::env::temp_dir().join(format!("shade-browser-{}-{nanos}-{k}", std::process::id()));
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::other("no fresh temporary directory"))
}

/// What the reader thread hands over: one protocol message, or why the
/// pipe ended.
type Incoming = Result<Value, String>;

/// A running browser with the DevTools protocol on fds 3 and 4.
pub struct Browser {
    child: Child,
    commands: File,
    incoming: Receiver<Incoming>,
    reader: Option<JoinHandle<()>>,
    next_id: u64,
    pub profile: PathBuf,
    pub stderr_path: PathBuf,
    /// Set once the browser timed out, crashed or closed the pipe: every
    /// later call fails at once with this.
    pub broken: Option<String>,
}

impl Browser {
    /// Starts `exe` with a fresh profile and the DevTools pipe.
    pub fn spawn(exe: &Path, extra: &[String]) -> std::io::Result<Browser> {
        let profile = fresh_dir()?;
        let stderr_path = profile.with_extension("stderr");
        let stderr = File::create(&stderr_path)?;
        let (cmd_read, cmd_write) = pipe()?;
        let (resp_read, resp_write) = match pipe() {
            Ok(p) => p,
            Err(e) => {
                close(cmd_read);
                close(cmd_write);
                return Err(e);
            }
        };
        let mut command = Command::new(exe);
        command
            .args(SWITCHES)
            .arg(format!("--user-data-dir={}", profile.join("profile").display()))
            .arg("--remote-debugging-pipe")
            .args(extra)
            .arg("about:blank")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(stderr);
        // SAFETY: the closure only calls async-signal-safe functions
        // (fcntl, dup2, close, setpgid, prctl) between fork and exec.
        unsafe {
            command.pre_exec(move || {
                // Move both ends out of the way first, so that neither is
                // overwritten by the other's dup2.
                let a = libc::fcntl(cmd_read, libc::F_DUPFD, 10);
                let b = libc::fcntl(resp_write, libc::F_DUPFD, 10);
                if a < 0 || b < 0 || libc::dup2(a, 3) < 0 || libc::dup2(b, 4) < 0 {
                    return Err(std::io::Error::last_os_error());
                }
                libc::close(a);
                libc::close(b);
                // Its own process group, so that dropping the runner can
                // end the browser and every helper process it started.
                libc::setpgid(0, 0);
                #[cfg(target_os = "linux")]
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                Ok(())
            });
        }
        let spawned = command.spawn();
        close(cmd_read);
        close(resp_write);
        let child = match spawned {
            Ok(c) => c,
            Err(e) => {
                close(cmd_write);
                close(resp_read);
                let _ = std::fs::remove_dir_all(&profile);
                let _ = std::fs::remove_file(&stderr_path);
                return Err(e);
            }
        };
        // SAFETY: the descriptors are ours and each is wrapped once.
        let commands = unsafe { File::from_raw_fd(cmd_write) };
        let responses = unsafe { File::from_raw_fd(resp_read) };
        let (tx, rx) = mpsc::channel();
        let reader = std::thread::Builder::new()
            .name("shade-browser-cdp".into())
            .spawn(move || {
                let mut r = BufReader::with_capacity(1 << 20, responses);
                loop {
                    let mut buf = Vec::new();
                    match r.read_until(0, &mut buf) {
                        Ok(0) => {
                            let _ = tx.send(Err("the browser closed the DevTools pipe".into()));
                            return;
                        }
                        Ok(_) => {
                            if buf.last() == Some(&0) {
                                buf.pop();
                            }
                            let msg = serde_json::from_slice::<Value>(&buf)
                                .map_err(|e| format!("malformed DevTools message: {e}"));
                            if tx.send(msg).is_err() {
                                return;
                            }
                        }
                        Err(e) => {
                            let _ = tx.send(Err(format!("reading the DevTools pipe: {e}")));
                            return;
                        }
                    }
                }
            })
            .ok();
        Ok(Browser { child, commands, incoming: rx, reader, next_id: 1, profile, stderr_path, broken: None })
    }

    /// The browser's process id (also its process group's).
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The last lines the browser wrote to stderr (for error messages).
    pub fn stderr_tail(&self) -> String {
        let text = std::fs::read_to_string(&self.stderr_path).unwrap_or_default();
        let lines: Vec<&str> =
            text.lines().filter(|l| !l.contains("dbus") && !l.contains("zygote") && !l.trim().is_empty()).collect();
        lines[lines.len().saturating_sub(8)..].join("\n")
    }

    /// Sends one command and waits for its answer (the `result` object).
    pub fn call(
        &mut self,
        session: Option<&str>,
        method: &str,
        params: Value,
        timeout: Duration,
    ) -> Result<Value, String> {
        if let Some(b) = &self.broken {
            return Err(b.clone());
        }
        let id = self.next_id;
        self.next_id += 1;
        let mut msg = json!({ "id": id, "method": method, "params": params });
        if let Some(s) = session {
            msg["sessionId"] = json!(s);
        }
        let mut bytes = serde_json::to_vec(&msg).map_err(|e| e.to_string())?;
        bytes.push(0);
        if let Err(e) = self.commands.write_all(&bytes).and_then(|()| self.commands.flush()) {
            return Err(self.fail(format!("writing to the DevTools pipe: {e}")));
        }
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.incoming.recv_timeout(left) {
                Ok(Ok(m)) => {
                    if m.get("id").and_then(Value::as_u64) != Some(id) {
                        continue; // an event, or the answer to an abandoned call
                    }
                    if let Some(err) = m.get("error") {
                        return Err(format!(
                            "{method}: {}",
                            err.get("message").and_then(Value::as_str).unwrap_or("error")
                        ));
                    }
                    return Ok(m.get("result").cloned().unwrap_or(Value::Null));
                }
                Ok(Err(e)) => return Err(self.fail(e)),
                Err(RecvTimeoutError::Timeout) => {
                    let exited = match self.child.try_wait() {
                        Ok(Some(status)) => format!(" (the browser exited: {status})"),
                        _ => String::new(),
                    };
                    return Err(self.fail(format!(
                        "the browser did not answer {method} within {:.0} s{exited}; it is hung or busy, and was stopped",
                        timeout.as_secs_f64()
                    )));
                }
                Err(RecvTimeoutError::Disconnected) => return Err(self.fail("the DevTools reader stopped".into())),
            }
        }
    }

    fn fail(&mut self, message: String) -> String {
        let tail = self.stderr_tail();
        let full = if tail.is_empty() { message } else { format!("{message}\nbrowser stderr:\n{tail}") };
        self.broken = Some(full.clone());
        self.kill();
        full
    }

    /// Ends the browser and its helper processes (its process group).
    fn kill(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let pid = self.child.id() as libc::pid_t;
            // SAFETY: signals the process group this module created for
            // the child (its pgid is its pid).
            unsafe {
                libc::kill(-pid, libc::SIGKILL);
            }
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        if self.broken.is_none() {
            // A clean close first, so the profile is not left locked.
            let _ = self.call(None, "Browser.close", json!({}), Duration::from_secs(3));
            let deadline = Instant::now() + Duration::from_secs(3);
            while Instant::now() < deadline {
                if let Ok(Some(_)) = self.child.try_wait() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        }
        // Whatever is left of the group (helpers, or a browser that did not
        // close) is killed.
        let pid = self.child.id() as libc::pid_t;
        // SAFETY: as in `kill`.
        unsafe {
            libc::kill(-pid, libc::SIGKILL);
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        // The reader ends when the pipe closes; it is not waited for, so
        // that nothing here can hang.
        drop(self.reader.take());
        let _ = std::fs::remove_dir_all(&self.profile);
        let _ = std::fs::remove_file(&self.stderr_path);
    }
}

/// A one-page HTTP server on 127.0.0.1: WebGPU needs a secure context, and
/// `about:blank` opened over the protocol is not one; `http://127.0.0.1` is.
pub struct PageServer {
    pub url: String,
    stop: Arc<AtomicBool>,
    addr: std::net::SocketAddr,
    thread: Option<JoinHandle<()>>,
}

const PAGE: &str = "<!doctype html><meta charset=\"utf-8\"><title>shade-browser</title>";

impl PageServer {
    pub fn start() -> std::io::Result<PageServer> {
        let listener = TcpListener::bind("127.0.0.1:0")?;
        let addr = listener.local_addr()?;
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::Builder::new().name("shade-browser-http".into()).spawn(move || {
            for stream in listener.incoming() {
                if flag.load(Ordering::SeqCst) {
                    return;
                }
                if let Ok(s) = stream {
                    serve(s);
                }
            }
        })?;
        Ok(PageServer { url: format!("http://{addr}/"), stop, addr, thread: Some(thread) })
    }
}

fn serve(mut s: TcpStream) {
    let _ = s.set_read_timeout(Some(Duration::from_secs(5)));
    let mut head = Vec::new();
    let mut buf = [0u8; 1024];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") && head.len() < 16384 {
        match s.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => head.extend_from_slice(&buf[..n]),
        }
    }
    let root = head.starts_with(b"GET / ");
    let (status, body) = if root { ("200 OK", PAGE) } else { ("404 Not Found", "") };
    let response = format!(
        "HTTP/1.1 {status}\r\nContent-Type: text/html; charset=utf-8\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    let _ = s.write_all(response.as_bytes());
}

impl Drop for PageServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        // Wake the accept loop so that it sees the flag.
        let _ = TcpStream::connect_timeout(&self.addr, Duration::from_secs(1));
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
