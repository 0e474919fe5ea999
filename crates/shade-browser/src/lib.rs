//! Headless Chromium's WebGPU (Dawn, with Tint as its WGSL compiler, on
//! SwiftShader where there is no GPU) as a WGSL implementation.
//!
//! [`BrowserRunner::launch`] starts the browser headless with WebGPU
//! enabled, a fresh profile and the Chrome DevTools Protocol on a pipe
//! (fd 3 carries commands in, fd 4 answers out, each JSON message ended by
//! a NUL byte). It opens one page, served from a tiny HTTP server on
//! 127.0.0.1 (WebGPU needs a secure context, which `about:blank` opened
//! over the protocol is not), attaches to it, installs `page.js` and asks
//! for an adapter and a device once. Everything afterwards is one
//! `Runtime.evaluate` of a call into that script, with the data as JSON
//! (bytes as base64) and a JSON string back.
//!
//! - [`BrowserRunner::compilation_info`] (and [`BrowserRunner::compilation_infos`]
//!   for many modules in one round trip): Tint's messages for a module,
//!   from `GPUShaderModule.getCompilationInfo()`.
//! - [`shade_job::Runner::run`]: one compute dispatch, with uniform and
//!   storage buffers and `rgba32float` textures with mip levels; the
//!   read-write storage buffers are read back.
//!
//! The browser is always ended: dropping the runner closes it and kills its
//! process group, and every call has a time limit after which the browser
//! is killed and the call fails with a message saying so.

mod process;

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde_json::{Value, json};
use shade_job::{Job, ResourceKind, RunError, Runner};

use process::{Browser, PageServer};

/// The environment variable naming the browser executable.
pub const CHROMIUM_VAR: &str = "SHADEC_CHROMIUM";

/// The Debian package that provides the browser.
pub const PACKAGE: &str = "chromium";

/// How to start the browser.
#[derive(Clone, Debug)]
pub struct LaunchOptions {
    /// The executable; `None` finds it (see [`find_chromium`]).
    pub executable: Option<PathBuf>,
    /// The limit for starting up and for each call afterwards.
    pub timeout: Duration,
    /// More command line switches.
    pub extra_args: Vec<String>,
}

impl Default for LaunchOptions {
    fn default() -> Self {
        LaunchOptions { executable: None, timeout: Duration::from_secs(120), extra_args: Vec::new() }
    }
}

/// Why the browser could not be used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LaunchError {
    /// No browser executable was found.
    NotFound(String),
    /// The browser runs, but WebGPU gives no adapter.
    NoAdapter(String),
    /// Starting it, or speaking to it, failed.
    Failed(String),
}

impl LaunchError {
    /// Whether the environment lacks the browser or an adapter (a test
    /// skips then, unless `shade_job::gpu_required()`), rather than the
    /// browser misbehaving.
    pub fn is_missing(&self) -> bool {
        matches!(self, LaunchError::NotFound(_) | LaunchError::NoAdapter(_))
    }
}

impl fmt::Display for LaunchError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LaunchError::NotFound(m) => write!(
                f,
                "{m}: install the Debian package `{PACKAGE}` (apt-get install {PACKAGE}) or set {CHROMIUM_VAR} to a Chromium executable"
            ),
            LaunchError::NoAdapter(m) => write!(f, "headless Chromium gives no WebGPU adapter: {m}"),
            LaunchError::Failed(m) => write!(f, "headless Chromium: {m}"),
        }
    }
}

impl std::error::Error for LaunchError {}

/// The browser to start: `$SHADEC_CHROMIUM` if set, else
/// `/usr/bin/chromium`, else `chromium` or `chromium-browser` on `PATH`.
pub fn find_chromium() -> Result<PathBuf, LaunchError> {
    if let Some(p) = std::env::var_os(CHROMIUM_VAR).filter(|p| !p.is_empty()) {
        let p = PathBuf::from(p);
        return if is_executable(&p) {
            Ok(p)
        } else {
            Err(LaunchError::NotFound(format!("{CHROMIUM_VAR}={} is not an executable file", p.display())))
        };
    }
    let fixed = Path::new("/usr/bin/chromium");
    if is_executable(fixed) {
        return Ok(fixed.to_path_buf());
    }
    if let Some(path) = std::env::var_os("PATH") {
        for dir in std::env::split_paths(&path) {
            for name in ["chromium", "chromium-browser"] {
                let p = dir.join(name);
                if is_executable(&p) {
                    return Ok(p);
                }
            }
        }
    }
    Err(LaunchError::NotFound("no Chromium found (/usr/bin/chromium, `chromium` on PATH)".into()))
}

fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

/// The adapter WebGPU gave (`GPUAdapterInfo`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AdapterInfo {
    pub vendor: String,
    pub architecture: String,
    pub device: String,
    pub description: String,
    /// `isFallbackAdapter`: true for SwiftShader, the CPU implementation.
    pub fallback: bool,
}

/// The kind of a compiler message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MessageKind {
    Error,
    Warning,
    Info,
}

/// One of Tint's messages (`GPUCompilationMessage`): 1-based line and
/// column in UTF-16 units, as WebGPU reports them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Message {
    pub kind: MessageKind,
    pub line: u32,
    pub column: u32,
    pub text: String,
}

impl fmt::Display for Message {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let kind = match self.kind {
            MessageKind::Error => "error",
            MessageKind::Warning => "warning",
            MessageKind::Info => "info",
        };
        write!(f, "{}:{}: {kind}: {}", self.line, self.column, self.text)
    }
}

/// Headless Chromium's WebGPU, one page and one device for every call.
pub struct BrowserRunner {
    // Dropped in this order: the browser first, then the page server.
    browser: Browser,
    _server: PageServer,
    session: String,
    timeout: Duration,
    version: String,
    adapter: AdapterInfo,
}

impl BrowserRunner {
    /// Starts the browser found by [`find_chromium`], with the default time limit.
    pub fn launch() -> Result<BrowserRunner, LaunchError> {
        BrowserRunner::launch_with(&LaunchOptions::default())
    }

    pub fn launch_with(options: &LaunchOptions) -> Result<BrowserRunner, LaunchError> {
        let exe = match &options.executable {
            Some(p) if is_executable(p) => p.clone(),
            Some(p) => return Err(LaunchError::NotFound(format!("{} is not an executable file", p.display()))),
            None => find_chromium()?,
        };
        let server = PageServer::start().map_err(|e| LaunchError::Failed(format!("serving the page: {e}")))?;
        let browser = Browser::spawn(&exe, &options.extra_args)
            .map_err(|e| LaunchError::Failed(format!("starting {}: {e}", exe.display())))?;
        let mut runner = BrowserRunner {
            browser,
            _server: server,
            session: String::new(),
            timeout: options.timeout,
            version: String::new(),
            adapter: AdapterInfo::default(),
        };
        runner.start().map_err(LaunchError::Failed)?.map_err(LaunchError::NoAdapter)?;
        Ok(runner)
    }

    /// Opens the page, installs the script, gets the device. The outer
    /// error is a protocol failure, the inner one a missing adapter.
    fn start(&mut self) -> Result<Result<(), String>, String> {
        let t = self.timeout;
        let version = self.browser.call(None, "Browser.getVersion", json!({}), t)?;
        self.version = version.get("product").and_then(Value::as_str).unwrap_or("Chromium").to_string();
        let url = self._server.url.clone();
        self.session = open_target(&mut self.browser, &url, t)?;
        self.evaluate_value(include_str!("page.js"), false)?;
        let init: Value = self.evaluate_json("shadeInit()")?;
        if let Some(e) = init.get("error").and_then(Value::as_str) {
            return Ok(Err(e.to_string()));
        }
        let Some(a) = init.get("adapter").filter(|a| !a.is_null()) else {
            return Ok(Err("navigator.gpu.requestAdapter() returned null".into()));
        };
        let s = |k: &str| a.get(k).and_then(Value::as_str).unwrap_or("").to_string();
        self.adapter = AdapterInfo {
            vendor: s("vendor"),
            architecture: s("architecture"),
            device: s("device"),
            description: s("description"),
            fallback: a.get("fallback").and_then(Value::as_bool).unwrap_or(false),
        };
        Ok(Ok(()))
    }

    /// `Runtime.evaluate` in the page; the value it gives (a promise is
    /// awaited).
    fn evaluate_value(&mut self, expression: &str, await_promise: bool) -> Result<Value, String> {
        evaluate_in(&mut self.browser, &self.session, expression, await_promise, self.timeout)
    }

    /// Evaluates a call that resolves to a JSON string, and parses it.
    fn evaluate_json(&mut self, expression: &str) -> Result<Value, String> {
        let v = self.evaluate_value(expression, true)?;
        let text = v.as_str().ok_or("the page did not answer with a string")?;
        serde_json::from_str(text).map_err(|e| format!("the page's answer is not JSON: {e}"))
    }

    /// The browser's product string, e.g. `Chrome/156.0.8078.129`.
    pub fn version(&self) -> &str {
        &self.version
    }

    /// The browser's process id; it leads a process group of its own that
    /// dropping the runner ends.
    pub fn process_id(&self) -> u32 {
        self.browser.pid()
    }

    pub fn adapter(&self) -> &AdapterInfo {
        &self.adapter
    }

    /// Tint's messages for one module.
    pub fn compilation_info(&mut self, wgsl: &str) -> Result<Vec<Message>, RunError> {
        Ok(self.compilation_infos(&[wgsl])?.pop().unwrap_or_default())
    }

    /// Tint's messages for each module, in one round trip.
    pub fn compilation_infos(&mut self, modules: &[&str]) -> Result<Vec<Vec<Message>>, RunError> {
        let arg = serde_json::to_string(modules).map_err(|e| RunError::Run(e.to_string()))?;
        let v = self.evaluate_json(&format!("shadeCompile({arg})")).map_err(RunError::Run)?;
        let lists = v.as_array().filter(|l| l.len() == modules.len()).ok_or_else(|| {
            RunError::Run(format!("expected {} message lists from the page, got {v:.200}", modules.len()))
        })?;
        Ok(lists.iter().map(|l| l.as_array().map(|ms| ms.iter().map(message).collect()).unwrap_or_default()).collect())
    }
}

/// Opens a tab at `url`, attaches to it and waits until it has loaded;
/// the session id.
fn open_target(browser: &mut Browser, url: &str, t: Duration) -> Result<String, String> {
    let target = browser.call(None, "Target.createTarget", json!({ "url": url }), t)?;
    let target_id = target.get("targetId").and_then(Value::as_str).ok_or("Target.createTarget: no targetId")?;
    let attached = browser.call(None, "Target.attachToTarget", json!({ "targetId": target_id, "flatten": true }), t)?;
    let session =
        attached.get("sessionId").and_then(Value::as_str).ok_or("Target.attachToTarget: no sessionId")?.to_string();
    // Wait until the page, not the initial about:blank, has loaded.
    let deadline = std::time::Instant::now() + t;
    loop {
        let v = evaluate_in(browser, &session, "location.href + ' ' + document.readyState", false, t)?;
        if v.as_str().is_some_and(|s| s.starts_with(url) && s.ends_with(" complete")) {
            return Ok(session);
        }
        if std::time::Instant::now() > deadline {
            return Err(format!("the page {url} did not load within {:.0} s", t.as_secs_f64()));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `Runtime.evaluate` in a session; the value it gives (a promise is
/// awaited when asked).
fn evaluate_in(
    browser: &mut Browser,
    session: &str,
    expression: &str,
    await_promise: bool,
    timeout: Duration,
) -> Result<Value, String> {
    let params = json!({ "expression": expression, "awaitPromise": await_promise, "returnByValue": true });
    let r = browser.call(Some(session), "Runtime.evaluate", params, timeout)?;
    if let Some(ex) = r.get("exceptionDetails") {
        let text = ex
            .pointer("/exception/description")
            .or_else(|| ex.get("text"))
            .and_then(Value::as_str)
            .unwrap_or("an exception");
        return Err(format!("in the page: {text}"));
    }
    Ok(r.pointer("/result/value").cloned().unwrap_or(Value::Null))
}

/// One tab of headless Chromium showing a web page of someone else's
/// server (such as the preview page of `shadec serve`): evaluate script in
/// it, take screenshots. Dropping it ends the browser, as for
/// [`BrowserRunner`].
pub struct Page {
    browser: Browser,
    session: String,
    timeout: Duration,
}

impl Page {
    /// Starts the browser and opens `url` (an `http://127.0.0.1` page is a
    /// secure context, so it gets WebGPU).
    pub fn open(url: &str, options: &LaunchOptions) -> Result<Page, LaunchError> {
        let exe = match &options.executable {
            Some(p) if is_executable(p) => p.clone(),
            Some(p) => return Err(LaunchError::NotFound(format!("{} is not an executable file", p.display()))),
            None => find_chromium()?,
        };
        let mut browser = Browser::spawn(&exe, &options.extra_args)
            .map_err(|e| LaunchError::Failed(format!("starting {}: {e}", exe.display())))?;
        let session = open_target(&mut browser, url, options.timeout).map_err(LaunchError::Failed)?;
        Ok(Page { browser, session, timeout: options.timeout })
    }

    /// Evaluates `expression` in the page (a promise is awaited); its value
    /// as JSON.
    pub fn evaluate(&mut self, expression: &str) -> Result<Value, String> {
        evaluate_in(&mut self.browser, &self.session, expression, true, self.timeout)
    }

    /// Sends any DevTools command to the page's session; its result.
    pub fn command(&mut self, method: &str, params: Value) -> Result<Value, String> {
        self.browser.call(Some(&self.session.clone()), method, params, self.timeout)
    }

    /// A PNG of the page as shown (`Page.captureScreenshot`).
    pub fn screenshot_png(&mut self) -> Result<Vec<u8>, String> {
        let r = self.browser.call(
            Some(&self.session.clone()),
            "Page.captureScreenshot",
            json!({ "format": "png" }),
            self.timeout,
        )?;
        r.get("data").and_then(Value::as_str).and_then(unbase64).ok_or_else(|| "no screenshot data".to_string())
    }

    /// Sets the size of the page's viewport in CSS pixels.
    pub fn set_viewport(&mut self, width: u32, height: u32) -> Result<(), String> {
        self.browser
            .call(
                Some(&self.session.clone()),
                "Emulation.setDeviceMetricsOverride",
                json!({ "width": width, "height": height, "deviceScaleFactor": 1, "mobile": false }),
                self.timeout,
            )
            .map(|_| ())
    }

    /// The browser's process id; it leads a process group of its own that
    /// dropping the page ends.
    pub fn process_id(&self) -> u32 {
        self.browser.pid()
    }
}

fn message(m: &Value) -> Message {
    let kind = match m.get("kind").and_then(Value::as_str) {
        Some("error") => MessageKind::Error,
        Some("warning") => MessageKind::Warning,
        _ => MessageKind::Info,
    };
    let n = |k: &str| m.get(k).and_then(Value::as_u64).unwrap_or(0) as u32;
    Message {
        kind,
        line: n("line"),
        column: n("column"),
        text: m.get("text").and_then(Value::as_str).unwrap_or("").into(),
    }
}

impl Runner for BrowserRunner {
    fn describe(&self) -> String {
        let a = &self.adapter;
        let mut parts: Vec<&str> =
            [a.vendor.as_str(), a.architecture.as_str(), a.device.as_str(), a.description.as_str()]
                .into_iter()
                .filter(|s| !s.is_empty())
                .collect();
        parts.dedup();
        format!(
            "headless {} WebGPU: {}{}",
            self.version,
            if parts.is_empty() { "unnamed adapter".to_string() } else { parts.join(" ") },
            if a.fallback { " (fallback adapter)" } else { "" }
        )
    }

    fn run(&mut self, job: &Job) -> Result<Vec<Vec<u8>>, RunError> {
        let mut resources = Vec::new();
        let mut writable = 0;
        for r in &job.resources {
            let mut o = json!({ "group": r.group, "binding": r.binding });
            match &r.kind {
                ResourceKind::Uniform(data) => {
                    o["kind"] = json!("uniform");
                    o["data"] = json!(base64(data));
                }
                ResourceKind::Storage { data, read_only } => {
                    o["kind"] = json!("storage");
                    o["data"] = json!(base64(data));
                    o["read_only"] = json!(read_only);
                    writable += usize::from(!read_only);
                }
                ResourceKind::Texture(t) => {
                    if t.levels.is_empty() {
                        return Err(RunError::Run(format!("{}: a texture without levels", job.label)));
                    }
                    let levels: Vec<Value> = t
                        .levels
                        .iter()
                        .map(|l| {
                            let bytes: Vec<u8> = l.texels.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
                            json!({ "width": l.width, "height": l.height, "data": base64(&bytes) })
                        })
                        .collect();
                    for l in &t.levels {
                        if l.texels.len() != (l.width as usize) * (l.height as usize) {
                            return Err(RunError::Run(format!(
                                "{}: a {}x{} level with {} texels",
                                job.label,
                                l.width,
                                l.height,
                                l.texels.len()
                            )));
                        }
                    }
                    o["kind"] = json!("texture");
                    o["levels"] = json!(levels);
                }
            }
            resources.push(o);
        }
        let arg = json!({
            "wgsl": job.wgsl,
            "entry": job.entry_point,
            "resources": resources,
            "workgroups": job.workgroups,
        });
        let v = self
            .evaluate_json(&format!("shadeRun({arg})"))
            .map_err(|e| RunError::Run(format!("{}: {e}", job.label)))?;
        if let Some(m) = v.get("compile").and_then(Value::as_str) {
            return Err(RunError::Compile(format!("{}: {m}", job.label)));
        }
        if let Some(m) = v.get("error").and_then(Value::as_str) {
            return Err(RunError::Run(format!("{}: {m}", job.label)));
        }
        let outputs = v
            .get("outputs")
            .and_then(Value::as_array)
            .ok_or_else(|| RunError::Run(format!("{}: no outputs in the page's answer", job.label)))?;
        if outputs.len() != writable {
            return Err(RunError::Run(format!("{}: {} outputs for {writable} buffers", job.label, outputs.len())));
        }
        outputs
            .iter()
            .map(|o| {
                o.as_str()
                    .and_then(unbase64)
                    .ok_or_else(|| RunError::Run(format!("{}: an output is not base64", job.label)))
            })
            .collect()
    }
}

/// Standard base64 with padding (what `atob` reads and `btoa` writes).
pub fn base64(bytes: &[u8]) -> String {
    use ::base64::Engine;
    ::base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// The inverse of [`base64`] (padding optional); `None` for text that is
/// not base64.
pub fn unbase64(text: &str) -> Option<Vec<u8>> {
    use ::base64::Engine;
    use ::base64::engine::{DecodePaddingMode, GeneralPurpose, GeneralPurposeConfig};
    const LENIENT: GeneralPurpose = GeneralPurpose::new(
        &::base64::alphabet::STANDARD,
        GeneralPurposeConfig::new()
            .with_decode_padding_mode(DecodePaddingMode::Indifferent)
            .with_decode_allow_trailing_bits(true),
    );
    LENIENT.decode(text).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
        let bytes: Vec<u8> = (0..=255u8).chain(0..7).collect();
        for n in 0..bytes.len() {
            assert_eq!(unbase64(&base64(&bytes[..n])).as_deref(), Some(&bytes[..n]));
        }
        assert_eq!(unbase64("Zm9v!"), None);
        assert_eq!(unbase64("Zm8").as_deref(), Some(&b"fo"[..]), "padding is optional");
    }

    #[test]
    fn a_missing_executable_is_reported_as_missing() {
        let options = LaunchOptions { executable: Some(PathBuf::from("/nonexistent/chromium")), ..Default::default() };
        let err = BrowserRunner::launch_with(&options).err().expect("a browser that does not exist launched");
        assert!(err.is_missing(), "{err}");
        assert!(err.to_string().contains("/nonexistent/chromium") && err.to_string().contains("apt-get"), "{err}");
    }

    #[test]
    fn a_hung_browser_times_out_and_is_killed() {
        use std::os::unix::fs::PermissionsExt;
        let dir = process::fresh_dir().expect("temporary directory");
        let exe = dir.join("hung-browser");
        // Reads nothing from the pipe and never answers.
        std::fs::write(&exe, "#!/bin/sh\nexec sleep 60\n").expect("write script");
        std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).expect("chmod");
        let options =
            LaunchOptions { executable: Some(exe), timeout: Duration::from_millis(500), ..Default::default() };
        let start = std::time::Instant::now();
        let err = BrowserRunner::launch_with(&options).err().expect("a hung browser launched");
        let _ = std::fs::remove_dir_all(&dir);
        assert!(matches!(err, LaunchError::Failed(_)), "{err}");
        assert!(err.to_string().contains("did not answer"), "{err}");
        assert!(start.elapsed() < Duration::from_secs(10), "took {:?}", start.elapsed());
    }

    /// The browser, or `None` (with a message) where it is missing and not required.
    fn browser() -> Option<BrowserRunner> {
        match BrowserRunner::launch() {
            Ok(r) => Some(r),
            Err(e) if e.is_missing() && !shade_job::gpu_required() => {
                eprintln!("SKIPPED: {e}");
                None
            }
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn reports_messages_and_runs_a_job_with_every_resource_kind() {
        let Some(mut b) = browser() else { return };
        let d = b.describe();
        assert!(d.contains("Chrome/"), "{d}");
        let bad = b.compilation_info("fn f() -> f32 {\n  return 1;\n}\nfn g( {}").unwrap();
        assert!(bad.iter().any(|m| m.kind == MessageKind::Error && m.line == 4), "{bad:?}");
        assert!(b.compilation_info("fn f() -> f32 { return 1.0; }").unwrap().is_empty());
        let wgsl = r"
            @group(0) @binding(0) var<uniform> scale: vec4<f32>;
            @group(1) @binding(0) var<storage, read> xs: array<f32>;
            @group(1) @binding(1) var tex: texture_2d<f32>;
            @group(2) @binding(0) var<storage, read_write> out: array<f32>;
            @group(2) @binding(1) var<storage, read_write> levels: array<vec4<f32>>;
            @compute @workgroup_size(4)
            fn main(@builtin(global_invocation_id) id: vec3<u32>) {
                out[id.x] = xs[id.x] * scale.y;
                if id.x < 2u { levels[id.x] = textureLoad(tex, vec2<u32>(id.x, 0u), 0); }
                if id.x == 2u { levels[2] = textureLoad(tex, vec2<u32>(0u, 0u), 1); }
            }";
        let texture = shade_job::Texture {
            levels: vec![
                shade_job::Level {
                    width: 2,
                    height: 2,
                    texels: vec![[1.0, 2.0, 3.0, 4.0], [5.0; 4], [6.0; 4], [7.0; 4]],
                },
                shade_job::Level { width: 1, height: 1, texels: vec![[0.5, 0.25, 0.125, 1.0]] },
            ],
        };
        let res = |group, binding, kind| shade_job::Resource { group, binding, kind };
        let job = Job {
            label: "small".into(),
            wgsl: wgsl.into(),
            entry_point: "main".into(),
            resources: vec![
                res(0, 0, ResourceKind::Uniform(shade_job::f32_bytes(&[0.0, 3.0]))),
                res(1, 0, ResourceKind::Storage { data: shade_job::f32_bytes(&[1.0, 2.0, 3.0, 4.0]), read_only: true }),
                res(1, 1, ResourceKind::Texture(texture)),
                res(2, 0, ResourceKind::Storage { data: vec![0; 16], read_only: false }),
                res(2, 1, ResourceKind::Storage { data: vec![0; 48], read_only: false }),
            ],
            workgroups: [1, 1, 1],
        };
        let out = b.run(&job).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(out.len(), 2);
        assert_eq!(shade_job::bytes_f32(&out[0]), [3.0, 6.0, 9.0, 12.0]);
        assert_eq!(shade_job::bytes_f32(&out[1]), [1.0, 2.0, 3.0, 4.0, 5.0, 5.0, 5.0, 5.0, 0.5, 0.25, 0.125, 1.0]);
        // A module Tint rejects is a compile error, and the runner goes on.
        let mut broken = job.clone();
        broken.wgsl.push_str("\nfn oops() -> f32 { return 1u; }");
        assert!(matches!(b.run(&broken), Err(RunError::Compile(_))));
        assert_eq!(b.run(&job).unwrap()[0], out[0]);
    }

    #[test]
    fn the_browser_is_ended_when_a_test_panics() {
        let Some(b) = browser() else { return };
        let pid = b.process_id() as libc::pid_t;
        // SAFETY: signal 0 only asks whether the group exists.
        let group_alive = || unsafe { libc::kill(-pid, 0) } == 0;
        assert!(group_alive());
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
            let _owned = b;
            panic!("a failing test");
        }));
        assert!(result.is_err());
        // Helpers killed with the group are reaped by init, not by us: give it a moment.
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        while group_alive() && std::time::Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(50));
        }
        assert!(!group_alive(), "browser process group {pid} survived the runner");
    }
}
