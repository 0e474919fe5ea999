//! `shadec serve`: the live preview server's command line (crate
//! shade-serve does the work).

use std::net::IpAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use shade_serve::{Options, Server, Source};

pub const AFTER_HELP: &str = "\
Examples:
  shadec serve examples/shaders/marble.shade     the file's surfaces on a sphere and a plane
  shadec serve examples/scenes/default.toml --open
  shadec serve                                   the built-in default scene

Open the printed address in a browser with WebGPU (Chromium, Chrome, Edge,
Firefox 141+, Safari 26+). Drag to orbit, wheel to zoom. Every file the
scene reads is watched; a bad edit shows its diagnostics and keeps the
last good image. Ctrl-C stops the server.";

pub struct ServeArgs {
    pub input: Option<PathBuf>,
    pub host: Option<String>,
    pub port: u16,
    pub open: bool,
    pub spp: u32,
    pub size: Option<(u32, u32)>,
    pub root: Option<PathBuf>,
}

/// Blocks SIGINT and SIGTERM in this thread (and the threads it starts
/// afterwards), so that they are taken by `wait_for_signal` alone.
fn block_signals() -> libc::sigset_t {
    // SAFETY: a zeroed sigset_t is initialized by sigemptyset before use;
    // the calls only change this thread's signal mask.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        libc::sigaddset(&mut set, libc::SIGINT);
        libc::sigaddset(&mut set, libc::SIGTERM);
        libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut());
        set
    }
}

fn wait_for_signal(set: &libc::sigset_t) -> i32 {
    let mut sig = 0;
    // SAFETY: `set` was initialized by block_signals; sigwait writes `sig`.
    unsafe {
        libc::sigwait(set, &mut sig);
    }
    sig
}

pub fn run(args: &ServeArgs) -> ExitCode {
    let host: IpAddr = match args.host.as_deref().unwrap_or("127.0.0.1").parse() {
        Ok(h) => h,
        Err(_) => {
            eprintln!(
                "error: `--host {}` is not an IP address (such as 127.0.0.1 or 0.0.0.0)",
                args.host.as_deref().unwrap_or("")
            );
            return ExitCode::from(2);
        }
    };
    if !host.is_loopback() {
        eprintln!(
            "warning: serving on {host}: other machines on the network can see the page, the scene's \
             files and the renders (the default, 127.0.0.1, is this machine only)"
        );
    }
    let (input, temp) = match &args.input {
        Some(p) => (p.clone(), None),
        None => match crate::render::write_default_scene() {
            Ok(dir) => (dir.join("scenes/default.toml"), Some(dir)),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        },
    };
    let source = if input.extension().is_some_and(|e| e.eq_ignore_ascii_case("shade")) {
        Source::Shader(input)
    } else {
        Source::Scene(input)
    };
    let mut options = Options::new(source);
    options.host = host;
    options.port = args.port;
    options.spp = args.spp;
    options.size = args.size;
    options.root = args.root.clone();
    let signals = block_signals();
    let log: shade_serve::Log = Arc::new(|m: &str| {
        let m = m.trim_end();
        if !m.is_empty() {
            eprintln!("{m}");
        }
    });
    let code = match Server::start(options, log) {
        Ok(server) => {
            println!("serving {}", server.url());
            eprintln!("press Ctrl-C to stop");
            if args.open {
                if let Err(e) = std::process::Command::new("xdg-open")
                    .arg(server.url())
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::null())
                    .spawn()
                {
                    eprintln!("warning: cannot open a browser (xdg-open: {e}); open {} yourself", server.url());
                }
            }
            wait_for_signal(&signals);
            eprintln!("stopping");
            server.shutdown();
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    };
    if let Some(dir) = temp {
        let _ = std::fs::remove_dir_all(dir);
    }
    code
}
