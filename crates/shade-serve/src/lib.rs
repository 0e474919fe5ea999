//! The live preview server behind `shadec serve`.
//!
//! [`Server::start`] compiles a scene (or a default preview scene around one
//! `.shade` file), binds an HTTP server (127.0.0.1 by default) and serves a
//! page that runs the GPU ray caster of shade-gpu with the browser's
//! WebGPU. The page is a generic executor of a [`shade_gpu::Plan`]: the
//! server sends the module's WGSL and every binding's bytes
//! (`/api/plan`), the camera uniform for a view (`/api/view`), and the page
//! uploads them, casts a few strata a frame and adds them up (progressive
//! refinement; after all the strata its image is `render --gpu`'s).
//!
//! A watcher thread (notify) watches every file the scene was made from; on a change
//! the scene is loaded and compiled again and the page is told over
//! Server-Sent Events (`/api/events`): a new generation to fetch, or the
//! diagnostics as the command line renders them (the page keeps its last
//! good image). Parameter controls write the uniform blocks in the page,
//! so moving one never recompiles. `/api/reference` renders the same view
//! with the reference ray caster and compares it with the page's image.
//!
//! Nothing here prints: what the command line shows comes through the
//! [`Log`] callback.

mod build;
mod http;
mod view;

use std::ffi::OsString;
use std::net::{IpAddr, SocketAddr, TcpListener};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, mpsc};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};

pub use build::{Failure, Source, preview_scene_text};
pub use http::{MAX_BODY, MAX_REQUESTS};

/// Where messages for the person running the server go (one line or a
/// block of rendered diagnostics each).
pub type Log = Arc<dyn Fn(&str) + Send + Sync>;

/// How to serve.
#[derive(Clone, Debug)]
pub struct Options {
    pub source: Source,
    /// The address to bind (127.0.0.1 unless asked otherwise).
    pub host: IpAddr,
    /// The port; 0 picks a free one.
    pub port: u16,
    /// Samples per pixel the page accumulates (rounded up to a square).
    pub spp: u32,
    /// Image size (default: the scene's).
    pub size: Option<(u32, u32)>,
    /// The asset root (default: the scene's directory or its `root` key;
    /// for a `.shade` file, its directory).
    pub root: Option<PathBuf>,
    /// How often the watched files are looked at where notify's native
    /// watcher cannot watch them (its poll watcher is used there).
    pub poll: Duration,
}

impl Options {
    pub fn new(source: Source) -> Options {
        Options {
            source,
            host: IpAddr::from([127, 0, 0, 1]),
            port: 0,
            spp: 64,
            size: None,
            root: None,
            poll: Duration::from_millis(100),
        }
    }
}

/// What the server has now.
pub(crate) struct State {
    /// Incremented on every rebuild, good or bad.
    pub generation: u64,
    /// The generation of `good`.
    pub good_generation: u64,
    pub good: Option<Arc<build::Built>>,
    pub error: Option<Arc<Failure>>,
    /// The files to watch and what they looked like when last built.
    pub watched: Vec<(PathBuf, Option<Stamp>)>,
}

/// Size, modification time and identity (inode) of a file.
pub(crate) type Stamp = (u64, SystemTime, u64);

pub(crate) struct Shared {
    pub options: Options,
    pub state: Mutex<State>,
    pub changed: Condvar,
    pub stop: AtomicBool,
    pub compiles: AtomicU64,
    /// Requests being answered (an open event stream is one).
    pub connections: AtomicUsize,
    /// Host header values accepted (lower case, with the port).
    pub hosts: Vec<String>,
    /// Bound to every interface (0.0.0.0 or ::): any IP address literal
    /// with the port is accepted too (a DNS rebinding attack sends its own
    /// host name, never an address).
    pub any_address: Option<u16>,
    pub log: Log,
    /// The CPU reference render under way, or the last one.
    pub reference: Mutex<Progress>,
    /// Held while a reference render runs: one at a time (of any build),
    /// so `reference` follows one render.
    pub rendering: Mutex<()>,
}

/// How far a CPU reference render is: tiles finished of its total.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Progress {
    /// Reference renders started since the server started (this one's number).
    pub render: u64,
    pub done: u64,
    pub total: u64,
    pub running: bool,
}

impl Shared {
    pub fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub fn reference(&self) -> std::sync::MutexGuard<'_, Progress> {
        self.reference.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// A running preview server; [`Server::shutdown`] (or dropping it) stops it.
pub struct Server {
    shared: Arc<Shared>,
    url: String,
    addr: SocketAddr,
    threads: Vec<JoinHandle<()>>,
}

impl Server {
    /// Builds the scene once and starts serving. A scene or file that
    /// cannot be read, or an address that cannot be bound, is an error; a
    /// scene with errors is served (the page shows the diagnostics) and
    /// watched until it is fixed.
    pub fn start(options: Options, log: Log) -> Result<Server, String> {
        let main = match &options.source {
            Source::Scene(p) | Source::Shader(p) => p.clone(),
        };
        let meta = std::fs::metadata(&main).map_err(|e| format!("cannot read `{}`: {e}", main.display()))?;
        if !meta.is_file() {
            return Err(format!("`{}` is not a regular file", main.display()));
        }
        if let Some(r) = &options.root
            && !r.is_dir()
        {
            return Err(format!("the root `{}` is not a directory", r.display()));
        }
        let listener = TcpListener::bind((options.host, options.port))
            .map_err(|e| format!("cannot listen on {}:{}: {e}", options.host, options.port))?;
        let addr = listener.local_addr().map_err(|e| e.to_string())?;
        let host = match addr.ip() {
            IpAddr::V6(ip) => format!("[{ip}]"),
            IpAddr::V4(ip) => ip.to_string(),
        };
        let url = format!("http://{host}:{}/", addr.port());
        let mut hosts = vec![format!("{host}:{}", addr.port())];
        if addr.ip().is_loopback() {
            for h in ["127.0.0.1", "localhost", "[::1]"] {
                hosts.push(format!("{h}:{}", addr.port()));
            }
        }
        let shared = Arc::new(Shared {
            options,
            state: Mutex::new(State {
                generation: 0,
                good_generation: 0,
                good: None,
                error: None,
                watched: Vec::new(),
            }),
            changed: Condvar::new(),
            stop: AtomicBool::new(false),
            compiles: AtomicU64::new(0),
            connections: AtomicUsize::new(0),
            hosts,
            any_address: addr.ip().is_unspecified().then_some(addr.port()),
            log,
            reference: Mutex::new(Progress::default()),
            rendering: Mutex::new(()),
        });
        let http = tiny_http::Server::from_listener(listener, None)
            .map_err(|e| format!("cannot serve on {}:{}: {e}", shared.options.host, addr.port()))?;
        rebuild(&shared);
        let mut threads = Vec::new();
        let s = shared.clone();
        threads.push(
            std::thread::Builder::new()
                .name("shade-serve-http".into())
                .spawn(move || http::serve_loop(http, s))
                .map_err(|e| e.to_string())?,
        );
        let s = shared.clone();
        threads.push(
            std::thread::Builder::new()
                .name("shade-serve-watch".into())
                .spawn(move || watch_loop(s))
                .map_err(|e| e.to_string())?,
        );
        Ok(Server { shared, url, addr, threads })
    }

    /// The page's address, e.g. `http://127.0.0.1:8000/`.
    pub fn url(&self) -> &str {
        &self.url
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// How many times the scene has been loaded and compiled.
    pub fn compiles(&self) -> u64 {
        self.shared.compiles.load(Ordering::SeqCst)
    }

    /// The current generation (one per rebuild) and whether it built.
    pub fn generation(&self) -> (u64, bool) {
        let st = self.shared.lock();
        (st.generation, st.error.is_none())
    }

    /// Stops serving: the watcher and the HTTP server end (the port is
    /// closed when this returns), open event streams end, and this waits
    /// (a few seconds at most) for the requests being answered.
    pub fn shutdown(mut self) {
        self.stop_all();
    }

    fn stop_all(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        self.shared.changed.notify_all();
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        // tiny_http's accept thread closes the listener soon after its
        // server is dropped; wait until it has.
        let mut probe = self.addr;
        if probe.ip().is_unspecified() {
            probe.set_ip(match probe.ip() {
                IpAddr::V4(_) => IpAddr::from([127, 0, 0, 1]),
                IpAddr::V6(_) => IpAddr::from(std::net::Ipv6Addr::LOCALHOST),
            });
        }
        let deadline = Instant::now() + Duration::from_secs(2);
        while std::net::TcpStream::connect_timeout(&probe, Duration::from_millis(200)).is_ok()
            && Instant::now() < deadline
        {
            std::thread::sleep(Duration::from_millis(5));
        }
        let deadline = Instant::now() + Duration::from_secs(5);
        while self.shared.connections.load(Ordering::SeqCst) > 0 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop_all();
    }
}

fn stamp(p: &Path) -> Option<Stamp> {
    let m = std::fs::metadata(p).ok()?;
    #[cfg(unix)]
    let id = std::os::unix::fs::MetadataExt::ino(&m);
    #[cfg(not(unix))]
    let id = 0;
    Some((m.len(), m.modified().ok()?, id))
}

/// Loads and compiles the scene again and publishes the result.
fn rebuild(shared: &Shared) {
    let start = Instant::now();
    // What the watched files look like before they are read: a change
    // made while building is seen by the next look.
    let before: Vec<(PathBuf, Option<Stamp>)> =
        shared.lock().watched.iter().map(|(p, _)| (p.clone(), stamp(p))).collect();
    let result = build::build(&shared.options);
    shared.compiles.fetch_add(1, Ordering::SeqCst);
    let mut st = shared.lock();
    st.generation += 1;
    let files = match result {
        Ok(b) => {
            let b = Arc::new(b);
            let files = b.files.clone();
            (shared.log)(&format!(
                "built generation {} ({} objects, {} files) in {:.2} s",
                st.generation,
                b.objects(),
                files.len(),
                start.elapsed().as_secs_f64()
            ));
            if !b.warnings.is_empty() {
                (shared.log)(&b.warnings);
            }
            st.good = Some(b);
            st.good_generation = st.generation;
            st.error = None;
            files
        }
        Err(f) => {
            (shared.log)(&f.text);
            let mut files = f.files.clone();
            // Keep watching what the last good build read (an import that
            // fails to parse still changes when it is fixed).
            for (p, _) in &st.watched {
                if !files.contains(p) {
                    files.push(p.clone());
                }
            }
            st.error = Some(Arc::new(f));
            files
        }
    };
    st.watched = files
        .into_iter()
        .map(|p| {
            let s = before.iter().find(|(q, _)| *q == p).map_or_else(|| stamp(&p), |(_, s)| *s);
            (p, s)
        })
        .collect();
    drop(st);
    shared.changed.notify_all();
}

/// A watched file as notify names it: its directory (resolved) and name.
fn watch_key(p: &Path) -> Option<(PathBuf, OsString)> {
    let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    Some((std::fs::canonicalize(dir).ok()?, p.file_name()?.to_os_string()))
}

/// Whether an event may change a file the scene reads: it names one of
/// `keys` (or asks for a rescan) and is not just a read.
fn relevant(event: &notify::Result<notify::Event>, keys: &[(PathBuf, OsString)]) -> bool {
    use notify::EventKind;
    use notify::event::{AccessKind, AccessMode};
    let Ok(e) = event else { return true };
    if e.need_rescan() {
        return true;
    }
    if matches!(e.kind, EventKind::Access(a) if a != AccessKind::Close(AccessMode::Write)) {
        return false;
    }
    e.paths.iter().any(|p| {
        let (Some(dir), Some(name)) = (p.parent(), p.file_name()) else { return false };
        keys.iter().any(|(d, n)| d == dir && n == name)
    })
}

/// The watchers: notify's recommended one (inotify, FSEvents, ...), and
/// its poll watcher for a directory the first cannot watch.
struct Watchers {
    tx: mpsc::Sender<notify::Result<notify::Event>>,
    native: Option<notify::RecommendedWatcher>,
    poll: Option<notify::PollWatcher>,
    interval: Duration,
    /// The directories watched, and whether by the poll watcher.
    dirs: Vec<(PathBuf, bool)>,
}

impl Watchers {
    fn new(tx: mpsc::Sender<notify::Result<notify::Event>>, interval: Duration, log: &Log) -> Watchers {
        let native = notify::recommended_watcher(tx.clone())
            .map_err(|e| log(&format!("note: watching files by polling ({e})")))
            .ok();
        Watchers { tx, native, poll: None, interval, dirs: Vec::new() }
    }

    /// Watches exactly `dirs` (each without its subdirectories).
    fn set(&mut self, dirs: &[PathBuf], log: &Log) {
        use notify::{RecursiveMode, Watcher};
        for (d, polled) in std::mem::take(&mut self.dirs) {
            if dirs.contains(&d) {
                self.dirs.push((d, polled));
                continue;
            }
            let _ = match (polled, &mut self.native, &mut self.poll) {
                (false, Some(w), _) => w.unwatch(&d),
                (true, _, Some(w)) => w.unwatch(&d),
                _ => Ok(()),
            };
        }
        for d in dirs {
            if self.dirs.iter().any(|(e, _)| e == d) {
                continue;
            }
            let native = match &mut self.native {
                Some(w) => w.watch(d, RecursiveMode::NonRecursive),
                None => Err(notify::Error::generic("no native watcher")),
            };
            if native.is_ok() {
                self.dirs.push((d.clone(), false));
                continue;
            }
            if self.poll.is_none() {
                let config = notify::Config::default().with_poll_interval(self.interval);
                self.poll = notify::PollWatcher::new(self.tx.clone(), config)
                    .map_err(|e| log(&format!("warning: cannot watch files: {e}")))
                    .ok();
            }
            match self.poll.as_mut().map(|w| w.watch(d, RecursiveMode::NonRecursive)) {
                Some(Ok(())) => self.dirs.push((d.clone(), true)),
                Some(Err(e)) => log(&format!("warning: cannot watch `{}`: {e}", d.display())),
                None => {}
            }
        }
    }
}

/// Whether a watched file differs from what it was when last built.
fn stamps_changed(shared: &Shared) -> bool {
    shared.lock().watched.iter().any(|(p, s)| stamp(p) != *s)
}

/// Rebuilds when a file the scene reads changes: notify watches the
/// files' directories (an editor that saves by renaming a new file over
/// the old one is seen), events for other files or for reads are
/// dropped, and a rebuild happens only when a file's size, time or
/// identity differs from when it was read. A change made during a build
/// is seen by the look at the stamps that follows every build.
fn watch_loop(shared: Arc<Shared>) {
    let (tx, rx) = mpsc::channel();
    let mut watchers = Watchers::new(tx, shared.options.poll, &shared.log);
    while !shared.stop.load(Ordering::SeqCst) {
        let keys: Vec<(PathBuf, OsString)> = shared.lock().watched.iter().filter_map(|(p, _)| watch_key(p)).collect();
        let mut dirs: Vec<PathBuf> = keys.iter().map(|(d, _)| d.clone()).collect();
        dirs.sort();
        dirs.dedup();
        watchers.set(&dirs, &shared.log);
        let mut changed = stamps_changed(&shared);
        while !changed {
            if shared.stop.load(Ordering::SeqCst) {
                return;
            }
            if let Ok(event) = rx.recv_timeout(Duration::from_millis(100))
                && relevant(&event, &keys)
            {
                // Let the rest of a save arrive (the stamps cover what is dropped).
                std::thread::sleep(Duration::from_millis(20));
                while rx.try_recv().is_ok() {}
                changed = stamps_changed(&shared);
            }
        }
        if !shared.stop.load(Ordering::SeqCst) {
            rebuild(&shared);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use notify::event::{AccessKind, AccessMode, CreateKind, DataChange, ModifyKind};
    use notify::{Event, EventKind};

    #[test]
    fn only_changes_to_the_scene_files_are_relevant() {
        let keys = vec![(PathBuf::from("/d"), OsString::from("a.shade"))];
        let ev = |kind: EventKind, p: &str| Ok(Event::new(kind).add_path(PathBuf::from(p)));
        assert!(relevant(&ev(EventKind::Modify(ModifyKind::Data(DataChange::Any)), "/d/a.shade"), &keys));
        assert!(relevant(&ev(EventKind::Create(CreateKind::File), "/d/a.shade"), &keys));
        assert!(relevant(&ev(EventKind::Access(AccessKind::Close(AccessMode::Write)), "/d/a.shade"), &keys));
        assert!(!relevant(&ev(EventKind::Access(AccessKind::Open(AccessMode::Any)), "/d/a.shade"), &keys));
        assert!(!relevant(&ev(EventKind::Modify(ModifyKind::Any), "/d/a.tmp"), &keys));
        assert!(!relevant(&ev(EventKind::Modify(ModifyKind::Any), "/e/a.shade"), &keys));
    }
}
