//! The language server of shadec (`shadec lsp`), over the Language Server
//! Protocol: diagnostics on open and on every change (the same as
//! `shadec check`), hover, go to definition, references, completion,
//! signature help, document symbols and semantic tokens.
//!
//! The analysis is the checker's for diagnostics ([`shade_check`], through
//! a loader whose open documents override the disk) and a name resolution
//! of its own over the syntax trees for everything else ([`index`]), which
//! also works on files with errors.

pub mod analysis;
pub mod complete;
pub mod describe;
pub mod diagnostics;
pub mod hover;
pub mod index;
pub mod locate;
pub mod overlay;
pub mod semantic;
pub mod server;
pub mod signature;
pub mod symbols;
pub mod text;
pub mod types;
pub mod uri;

use lsp_server::Connection;

pub use server::{Error, serve};

/// Stack size of the thread that serves: the checker and the syntax tree
/// walks are bounded, but deep inputs still like room.
const STACK: usize = 256 << 20;

/// Serves `conn` on a new thread (the way [`run_stdio`] does); the handle
/// gives the result once the client has shut the server down.
pub fn spawn(conn: Connection) -> std::io::Result<std::thread::JoinHandle<Result<(), Error>>> {
    std::thread::Builder::new().name("shade-lsp".into()).stack_size(STACK).spawn(move || serve(&conn))
}

/// Serves on standard input and output until the client shuts it down.
pub fn run_stdio() -> Result<(), Error> {
    let (conn, io) = Connection::stdio();
    let served = spawn(conn)?.join().map_err(|_| "the server thread panicked")?;
    served?;
    io.join()?;
    Ok(())
}
