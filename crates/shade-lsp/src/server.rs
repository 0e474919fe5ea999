//! The server: open documents, the analyses kept current on every change,
//! published diagnostics, and the dispatch of requests.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};

use lsp_server::{Connection, ErrorCode, Message, Notification, Request, RequestId, Response};
use lsp_types::notification::{
    DidChangeTextDocument, DidChangeWatchedFiles, DidCloseTextDocument, DidOpenTextDocument, DidSaveTextDocument,
    Notification as _, PublishDiagnostics,
};
use lsp_types::request::{
    Completion, DocumentSymbolRequest, GotoDefinition, HoverRequest, References, RegisterCapability, Request as _,
    SemanticTokensFullRequest, SignatureHelpRequest,
};
use lsp_types::{
    CompletionOptions, CompletionResponse, DidChangeTextDocumentParams, DidChangeWatchedFilesRegistrationOptions,
    DidCloseTextDocumentParams, DidOpenTextDocumentParams, DocumentSymbolResponse, FileSystemWatcher, GlobPattern,
    GotoDefinitionResponse, InitializeParams, Location, OneOf, Position, PublishDiagnosticsParams, Registration,
    RegistrationParams, SaveOptions, SemanticTokens, SemanticTokensFullOptions, SemanticTokensOptions,
    SemanticTokensResult, SemanticTokensServerCapabilities, ServerCapabilities, SignatureHelpOptions,
    TextDocumentPositionParams, TextDocumentSyncCapability, TextDocumentSyncKind, TextDocumentSyncOptions,
    TextDocumentSyncSaveOptions, Uri,
};
use shade_diag::{FileId, Span};

use crate::analysis::Analysis;
use crate::index::Def;
use crate::overlay::OverlayLoader;
use crate::text::{LineIndex, apply_change};
use crate::{complete, diagnostics, hover, semantic, signature, symbols, uri};

pub type Error = Box<dyn std::error::Error + Send + Sync>;

/// At most this many workspace files are read when finding references.
const MAX_WORKSPACE_FILES: usize = 2000;

struct Doc {
    uri: Uri,
    text: String,
    version: i32,
}

pub struct Server {
    docs: HashMap<PathBuf, Doc>,
    /// One analysis per open document, as the root.
    analyses: HashMap<PathBuf, Analysis>,
    /// The workspace folder: the asset root for texture paths and where
    /// references are looked for beyond the open documents.
    root: Option<PathBuf>,
    /// What was last published, by file.
    published: HashMap<PathBuf, Vec<lsp_types::Diagnostic>>,
}

pub fn capabilities() -> ServerCapabilities {
    ServerCapabilities {
        text_document_sync: Some(TextDocumentSyncCapability::Options(TextDocumentSyncOptions {
            open_close: Some(true),
            change: Some(TextDocumentSyncKind::INCREMENTAL),
            save: Some(TextDocumentSyncSaveOptions::SaveOptions(SaveOptions { include_text: Some(false) })),
            ..Default::default()
        })),
        hover_provider: Some(lsp_types::HoverProviderCapability::Simple(true)),
        definition_provider: Some(OneOf::Left(true)),
        references_provider: Some(OneOf::Left(true)),
        completion_provider: Some(CompletionOptions {
            trigger_characters: Some(vec![".".into(), "\"".into(), "/".into()]),
            ..Default::default()
        }),
        signature_help_provider: Some(SignatureHelpOptions {
            trigger_characters: Some(vec!["(".into(), ",".into()]),
            retrigger_characters: Some(vec![":".into()]),
            ..Default::default()
        }),
        document_symbol_provider: Some(OneOf::Left(true)),
        semantic_tokens_provider: Some(SemanticTokensServerCapabilities::SemanticTokensOptions(
            SemanticTokensOptions {
                legend: semantic::legend(),
                full: Some(SemanticTokensFullOptions::Bool(true)),
                range: None,
                ..Default::default()
            },
        )),
        ..Default::default()
    }
}

/// Runs the server on a connection until the client shuts it down.
pub fn serve(conn: &Connection) -> Result<(), Error> {
    let caps = serde_json::to_value(capabilities())?;
    let (id, params) = conn.initialize_start()?;
    let init = serde_json::json!({
        "capabilities": caps,
        "serverInfo": { "name": "shadec", "version": env!("CARGO_PKG_VERSION") },
    });
    conn.initialize_finish(id, init)?;
    let init: Option<InitializeParams> = serde_json::from_value(params).ok();
    let mut server = Server::new(init.as_ref().and_then(root_of));
    if init.as_ref().is_some_and(watches_files) {
        let reg = RegistrationParams {
            registrations: vec![Registration {
                id: "shade-files".into(),
                method: DidChangeWatchedFiles::METHOD.into(),
                register_options: serde_json::to_value(DidChangeWatchedFilesRegistrationOptions {
                    watchers: vec![FileSystemWatcher {
                        glob_pattern: GlobPattern::String("**/*.shade".into()),
                        kind: None,
                    }],
                })
                .ok(),
            }],
        };
        conn.sender.send(
            Request::new(RequestId::from("register-watchers".to_string()), RegisterCapability::METHOD.into(), reg)
                .into(),
        )?;
    }
    for msg in &conn.receiver {
        match msg {
            Message::Request(req) => {
                if conn.handle_shutdown(&req)? {
                    return Ok(());
                }
                let id = req.id.clone();
                let resp = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| server.request(req)))
                    .unwrap_or_else(|_| {
                        Response::new_err(id, ErrorCode::InternalError as i32, "internal error in shadec".into())
                    });
                conn.sender.send(resp.into())?;
            }
            Message::Notification(n) => {
                let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| server.notification(n)))
                    .unwrap_or_default();
                for m in out {
                    conn.sender.send(m)?;
                }
            }
            Message::Response(_) => {}
        }
    }
    Ok(())
}

#[allow(deprecated)] // `root_uri` is what older clients send.
fn root_of(init: &InitializeParams) -> Option<PathBuf> {
    let folder = init.workspace_folders.as_ref().and_then(|f| f.first()).map(|f| &f.uri);
    folder.or(init.root_uri.as_ref()).and_then(uri::to_path)
}

fn watches_files(init: &InitializeParams) -> bool {
    let ws = init.capabilities.workspace.as_ref();
    ws.and_then(|w| w.did_change_watched_files.as_ref()).and_then(|d| d.dynamic_registration).unwrap_or(false)
}

fn params<P: serde::de::DeserializeOwned>(id: &RequestId, value: serde_json::Value) -> Result<P, Response> {
    serde_json::from_value(value)
        .map_err(|e| Response::new_err(id.clone(), ErrorCode::InvalidParams as i32, format!("invalid parameters: {e}")))
}

/// A stand-in path for a document that is not a file (`untitled:`).
fn doc_path(u: &Uri) -> PathBuf {
    uri::to_path(u).map(|p| shade_check::normalize(&p)).unwrap_or_else(|| PathBuf::from(format!("/{}", u.as_str())))
}

impl Server {
    pub fn new(root: Option<PathBuf>) -> Server {
        Server { docs: HashMap::new(), analyses: HashMap::new(), root, published: HashMap::new() }
    }

    fn uri_of(&self, path: &Path) -> Option<Uri> {
        match self.docs.get(path) {
            Some(d) => Some(d.uri.clone()),
            None => uri::from_path(path),
        }
    }

    fn asset_root(&self) -> PathBuf {
        self.root.clone().unwrap_or_else(|| PathBuf::from("."))
    }

    fn analyze(&self, path: &Path, text: String, open: &HashMap<PathBuf, String>) -> Analysis {
        let mut an = Analysis::new(path, text, &mut OverlayLoader { open });
        shade_check::sandbox::confine_textures(&mut an.checked, &shade_check::Sandbox::new(&self.asset_root()));
        an
    }

    fn open_texts(&self) -> HashMap<PathBuf, String> {
        self.docs.iter().map(|(p, d)| (p.clone(), d.text.clone())).collect()
    }

    /// Checks every open document again and publishes the diagnostics of
    /// every open document, and of the files they import where those
    /// changed.
    fn refresh(&mut self) -> Vec<Message> {
        let open = self.open_texts();
        let mut analyses = HashMap::new();
        for (path, text) in &open {
            analyses.insert(path.clone(), self.analyze(path, text.clone(), &open));
        }
        self.analyses = analyses;
        let mut by_file: BTreeMap<PathBuf, Vec<lsp_types::Diagnostic>> = BTreeMap::new();
        for path in open.keys() {
            by_file.entry(path.clone()).or_default();
        }
        // A file's diagnostics are those of every check that read it: its
        // own, and those of the open files that import it (an import cycle
        // is only seen from the importing side).
        let mut roots: Vec<&PathBuf> = self.analyses.keys().collect();
        roots.sort();
        for root in roots {
            let an = &self.analyses[root];
            for (path, diags) in diagnostics::to_lsp(&an.checked.diagnostics, &an.checked.sources) {
                let entry = by_file.entry(path).or_default();
                for d in diags {
                    if !entry.contains(&d) {
                        entry.push(d);
                    }
                }
            }
        }
        let mut out = Vec::new();
        let stale: Vec<PathBuf> = self.published.keys().filter(|p| !by_file.contains_key(*p)).cloned().collect();
        for p in stale {
            by_file.insert(p, Vec::new());
        }
        for (path, diags) in by_file {
            let is_open = self.docs.contains_key(&path);
            if !is_open && self.published.get(&path) == Some(&diags) {
                continue;
            }
            let Some(uri) = self.uri_of(&path) else { continue };
            let version = self.docs.get(&path).map(|d| d.version);
            let params = PublishDiagnosticsParams { uri, diagnostics: diags.clone(), version };
            out.push(Notification::new(PublishDiagnostics::METHOD.into(), params).into());
            if diags.is_empty() && !is_open {
                self.published.remove(&path);
            } else {
                self.published.insert(path, diags);
            }
        }
        out
    }

    pub fn notification(&mut self, n: Notification) -> Vec<Message> {
        match n.method.as_str() {
            DidOpenTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidOpenTextDocumentParams>(n.params) else { return Vec::new() };
                let d = p.text_document;
                self.docs.insert(doc_path(&d.uri), Doc { uri: d.uri, text: d.text, version: d.version });
            }
            DidChangeTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidChangeTextDocumentParams>(n.params) else { return Vec::new() };
                let Some(doc) = self.docs.get_mut(&doc_path(&p.text_document.uri)) else { return Vec::new() };
                for c in p.content_changes {
                    apply_change(&mut doc.text, c.range, &c.text);
                }
                doc.version = p.text_document.version;
            }
            DidCloseTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidCloseTextDocumentParams>(n.params) else { return Vec::new() };
                let path = doc_path(&p.text_document.uri);
                self.docs.remove(&path);
                self.analyses.remove(&path);
            }
            DidSaveTextDocument::METHOD | DidChangeWatchedFiles::METHOD => {}
            _ => return Vec::new(),
        }
        self.refresh()
    }

    /// The analysis of a document: its own if it is open, else one made
    /// from the disk for this request.
    fn with_analysis<T>(&self, u: &Uri, f: impl FnOnce(&Analysis, FileId) -> T) -> Option<T> {
        let path = doc_path(u);
        if let Some(an) = self.analyses.get(&path) {
            return Some(f(an, FileId(0)));
        }
        let text = std::fs::read_to_string(&path).ok()?;
        let an = self.analyze(&path, text, &self.open_texts());
        Some(f(&an, FileId(0)))
    }

    pub fn request(&mut self, req: Request) -> Response {
        let id = req.id.clone();
        let result = match req.method.as_str() {
            HoverRequest::METHOD => {
                self.at_position(req.params, |an, file, offset| serde_json::to_value(hover::hover(an, file, offset)))
            }
            GotoDefinition::METHOD => self.at_position(req.params, |an, file, offset| {
                let loc = an.index.at(file, offset).and_then(|o| definition(an, o.def));
                serde_json::to_value(loc.map(GotoDefinitionResponse::Scalar))
            }),
            References::METHOD => match params::<lsp_types::ReferenceParams>(&id, req.params) {
                Ok(p) => {
                    serde_json::to_value(self.references(&p.text_document_position, p.context.include_declaration))
                }
                Err(e) => return e,
            },
            Completion::METHOD => self.at_position(req.params, |an, file, offset| {
                serde_json::to_value(CompletionResponse::Array(complete::complete(an, file, offset)))
            }),
            SignatureHelpRequest::METHOD => self.at_position(req.params, |an, file, offset| {
                serde_json::to_value(signature::signature_help(an, file, offset))
            }),
            DocumentSymbolRequest::METHOD => match params::<lsp_types::DocumentSymbolParams>(&id, req.params) {
                Ok(p) => {
                    let syms = self.with_analysis(&p.text_document.uri, symbols::document_symbols);
                    serde_json::to_value(syms.map(DocumentSymbolResponse::Nested))
                }
                Err(e) => return e,
            },
            SemanticTokensFullRequest::METHOD => match params::<lsp_types::SemanticTokensParams>(&id, req.params) {
                Ok(p) => {
                    let toks = self.with_analysis(&p.text_document.uri, semantic::tokens);
                    serde_json::to_value(
                        toks.map(|data| SemanticTokensResult::Tokens(SemanticTokens { result_id: None, data })),
                    )
                }
                Err(e) => return e,
            },
            _ => {
                return Response::new_err(id, ErrorCode::MethodNotFound as i32, format!("unsupported: {}", req.method));
            }
        };
        match result {
            Ok(v) => Response { id, response_result: Ok(v) },
            Err(e) => Response::new_err(id, ErrorCode::InternalError as i32, e.to_string()),
        }
    }

    /// Runs `f` on the analysis, file and byte offset of a position request.
    fn at_position(
        &self,
        value: serde_json::Value,
        f: impl FnOnce(&Analysis, FileId, usize) -> serde_json::Result<serde_json::Value>,
    ) -> serde_json::Result<serde_json::Value> {
        #[derive(serde::Deserialize)]
        #[serde(rename_all = "camelCase")]
        struct At {
            #[serde(flatten)]
            pos: TextDocumentPositionParams,
        }
        let at: At = serde_json::from_value(value)?;
        let u = at.pos.text_document.uri;
        let pos: Position = at.pos.position;
        self.with_analysis(&u, |an, file| {
            let offset = LineIndex::new(an.text(file)).offset(pos);
            f(an, file, offset)
        })
        .unwrap_or(Ok(serde_json::Value::Null))
    }

    fn references(&self, at: &TextDocumentPositionParams, include_declaration: bool) -> Vec<Location> {
        let Some(Some(target)) = self.with_analysis(&at.text_document.uri, |an, file| {
            let offset = LineIndex::new(an.text(file)).offset(at.position);
            an.index.at(file, offset).map(|o| key(an, o.def))
        }) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        let mut done: HashSet<PathBuf> = HashSet::new();
        let mut roots: Vec<&PathBuf> = self.analyses.keys().collect();
        roots.sort();
        for r in roots {
            self.collect(&self.analyses[r], &target, include_declaration, &mut done, &mut out);
        }
        if let Some(root) = &self.root {
            let open = self.open_texts();
            for path in shade_files(root) {
                let path = shade_check::normalize(&path);
                if done.contains(&path) {
                    continue;
                }
                let Ok(text) = std::fs::read_to_string(&path) else { continue };
                let an = Analysis::index_only(&path, text, &mut OverlayLoader { open: &open });
                self.collect(&an, &target, include_declaration, &mut done, &mut out);
            }
        }
        out
    }

    /// The occurrences of `target` in the files of `an` not yet `done`.
    fn collect(
        &self,
        an: &Analysis,
        target: &Key,
        include_declaration: bool,
        done: &mut HashSet<PathBuf>,
        out: &mut Vec<Location>,
    ) {
        for (i, file) in an.files.iter().enumerate() {
            if !done.insert(file.path.clone()) {
                continue;
            }
            let Some(occ) = an.index.occurrences.get(i) else { continue };
            let mut index = None;
            for o in occ {
                if (!include_declaration && o.declaration) || key(an, o.def) != *target {
                    continue;
                }
                let index = index.get_or_insert_with(|| LineIndex::new(an.text(FileId(i as u32))));
                if let Some(uri) = self.uri_of(&file.path) {
                    out.push(Location { uri, range: index.range(o.span.start as usize, o.span.end as usize) });
                }
            }
        }
    }
}

/// What identifies a definition across analyses (whose file ids differ).
#[derive(PartialEq, Eq, Debug)]
enum Key {
    At(PathBuf, u32),
    Other(Def),
}

fn key(an: &Analysis, def: Def) -> Key {
    let path = |f: FileId| an.files.get(f.0 as usize).map(|f| f.path.clone()).unwrap_or_default();
    match def {
        Def::Item(loc) => Key::At(path(loc.file), an.function(loc).map_or(0, |f| f.name.span.start)),
        Def::Param(loc, k) => {
            Key::At(path(loc.file), an.function(loc).and_then(|f| f.params.get(k)).map_or(0, |p| p.name.span.start))
        }
        Def::Var(span) => Key::At(path(span.file), span.start),
        Def::File(f) => Key::At(path(f), u32::MAX),
        other => Key::Other(other),
    }
}

fn location(an: &Analysis, span: Span) -> Option<Location> {
    let file = an.files.get(span.file.0 as usize)?;
    let index = LineIndex::new(an.text(span.file));
    Some(Location { uri: uri::from_path(&file.path)?, range: index.range(span.start as usize, span.end as usize) })
}

fn definition(an: &Analysis, def: Def) -> Option<Location> {
    let span = match def {
        Def::Item(loc) => an.function(loc)?.name.span,
        Def::Param(loc, k) => an.function(loc)?.params.get(k)?.name.span,
        Def::Var(span) => span,
        Def::File(f) => Span { file: f, start: 0, end: 0 },
        _ => return None,
    };
    location(an, span)
}

/// `.shade` files under a folder (not in hidden folders or `target`).
fn shade_files(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut work = vec![root.to_path_buf()];
    while let Some(dir) = work.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for e in entries.flatten() {
            let path = e.path();
            let name = e.file_name();
            let name = name.to_string_lossy();
            if name.starts_with('.') || name == "target" || name == "node_modules" {
                continue;
            }
            match e.file_type() {
                Ok(t) if t.is_dir() => work.push(path),
                Ok(t) if t.is_file() && path.extension().is_some_and(|x| x == "shade") => {
                    out.push(path);
                    if out.len() >= MAX_WORKSPACE_FILES {
                        return out;
                    }
                }
                _ => {}
            }
        }
    }
    out.sort();
    out
}
