//! Building a shade tree: hash-consed nodes with folding of constants.

use std::collections::HashMap;

use shade_diag::Span;

use crate::fold::{FoldError, fold};
use crate::ir::{Constant, Node, NodeId, ParamInfo, ShadeTree, TextureInfo};
use crate::types::Type;

/// Appends nodes in topological order. Equal nodes are shared, and nodes
/// whose operands are constants are folded.
#[derive(Default)]
pub struct Builder {
    pub nodes: Vec<Node>,
    pub types: Vec<Type>,
    pub spans: Vec<Span>,
    pub params: Vec<ParamInfo>,
    pub textures: Vec<TextureInfo>,
    pub projectors: Vec<String>,
    dedup: HashMap<(Node, Type), NodeId>,
}

impl Builder {
    pub fn new() -> Builder {
        Builder::default()
    }

    pub fn ty(&self, id: NodeId) -> Type {
        self.types[id.index()]
    }

    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.index()]
    }

    pub fn constant(&self, id: NodeId) -> Option<Constant> {
        match self.nodes.get(id.index()) {
            Some(Node::Const(c)) => Some(*c),
            _ => None,
        }
    }

    fn push_raw(&mut self, node: Node, ty: Type, span: Span) -> NodeId {
        if let Some(id) = self.dedup.get(&(node.clone(), ty)) {
            return *id;
        }
        let id = NodeId(self.nodes.len() as u32);
        self.nodes.push(node.clone());
        self.types.push(ty);
        self.spans.push(span);
        self.dedup.insert((node, ty), id);
        id
    }

    /// A constant node.
    pub fn constant_node(&mut self, c: Constant, span: Span) -> NodeId {
        self.push_raw(Node::Const(c), c.ty(), span)
    }

    /// Adds a node, folding it when its operands are constant. A fold that
    /// would give Inf or NaN (or overflow an int) leaves the node unfolded
    /// and returns the error beside it.
    pub fn add(&mut self, node: Node, ty: Type, span: Span) -> (NodeId, Option<FoldError>) {
        if let Node::Select { cond, accept, reject } = &node {
            if accept == reject {
                return (*accept, None);
            }
            if let Some(Constant::Bool(b)) = self.constant(*cond) {
                return (if b { *accept } else { *reject }, None);
            }
        }
        let ops = node.operands();
        let folded = {
            let consts: Vec<Option<Constant>> = ops.iter().map(|o| self.constant(*o)).collect();
            if consts.iter().all(|c| c.is_some()) && !matches!(node, Node::Const(_) | Node::Global(_) | Node::Param(_))
            {
                fold(&node, ty, &|i| consts[i])
            } else {
                Ok(None)
            }
        };
        match folded {
            Ok(Some(c)) if c.ty() == ty => (self.constant_node(c, span), None),
            Ok(_) => (self.push_raw(node, ty, span), None),
            Err(e) => (self.push_raw(node, ty, span), Some(e)),
        }
    }

    /// Finishes the tree for surface `name` with `root`, dropping unused nodes.
    pub fn finish(self, name: String, span: Span, docs: Vec<String>, root: NodeId) -> ShadeTree {
        let mut tree = ShadeTree {
            name,
            span,
            docs,
            params: self.params,
            textures: self.textures,
            projectors: self.projectors,
            nodes: self.nodes,
            types: self.types,
            spans: self.spans,
            root,
        };
        tree.compact();
        tree
    }
}
