//! The server driven in memory through real JSON-RPC messages.

mod common;
mod features;
mod robust;
