//! Signature help inside the argument list of a call.

use lsp_types::{
    Documentation, MarkupContent, MarkupKind, ParameterInformation, ParameterLabel, SignatureHelp, SignatureInformation,
};
use shade_diag::FileId;

use crate::analysis::Analysis;
use crate::describe::{Signature, builtin_signature, user_signature};
use crate::locate::call_at;

pub fn signature_help(an: &Analysis, file: FileId, offset: usize) -> Option<SignatureHelp> {
    let call = call_at(an.text(file), offset)?;
    let sigs: Vec<Signature> = if call.method {
        if call.callee != "normal" {
            return None;
        }
        vec![Signature {
            label: "normal(vec3 n) -> material".into(),
            params: vec![(7, 13)],
            names: vec!["n".into()],
            optional: vec![false],
            doc: "Replaces the shading normal of every lobe of the material.".into(),
        }]
    } else if let Some(loc) = an.visible_items(file).into_iter().find(|(n, _)| *n == call.callee).map(|(_, l)| l) {
        vec![user_signature(an, loc)?]
    } else {
        shade_ir::builtins::overloads(&call.callee).into_iter().map(builtin_signature).collect()
    };
    if sigs.is_empty() {
        return None;
    }
    let param_of = |s: &Signature| -> Option<usize> {
        match &call.named {
            Some(n) => s.names.iter().position(|p| p == n),
            None => (call.active < s.params.len()).then_some(call.active),
        }
    };
    // The first overload that has the parameter being written.
    let active = sigs.iter().position(|s| param_of(s).is_some()).unwrap_or(0);
    let active_param = param_of(&sigs[active]).unwrap_or(sigs[active].params.len()) as u32;
    let signatures = sigs
        .iter()
        .map(|s| SignatureInformation {
            label: s.label.clone(),
            documentation: (!s.doc.is_empty()).then(|| {
                Documentation::MarkupContent(MarkupContent { kind: MarkupKind::Markdown, value: s.doc.clone() })
            }),
            parameters: Some(
                s.params
                    .iter()
                    .map(|&(a, b)| ParameterInformation {
                        label: ParameterLabel::LabelOffsets([utf16_len(&s.label[..a]), utf16_len(&s.label[..b])]),
                        documentation: None,
                    })
                    .collect(),
            ),
            active_parameter: param_of(s).map(|k| k as u32),
        })
        .collect();
    Some(SignatureHelp { signatures, active_signature: Some(active as u32), active_parameter: Some(active_param) })
}

fn utf16_len(s: &str) -> u32 {
    s.chars().map(char::len_utf16).sum::<usize>() as u32
}
