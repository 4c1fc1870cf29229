//! The core IR, independent of serde.
//!
//! A [`Graph`] is a flat list of [`Node`]s in which every child comes earlier than its parent
//! (the shape of egg's `RecExpr`). Nodes are named by [`Id`], a typed index that only a
//! [`Graph`] hands out, so a well-formed graph is well-formed by construction: [`Graph::push`]
//! refuses a node whose children are not already in the graph.

use core::fmt;

/// A typed index of a node in one [`Graph`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Id(u32);

impl Id {
    /// The position in the node list.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for Id {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "%{}", self.0)
    }
}

/// A constant, compared and hashed by its bits (so `0.0` and `-0.0` are different constants,
/// as they must be).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct Const(u64);

impl Const {
    /// The constant `v`.
    #[inline]
    pub fn new(v: f64) -> Self {
        Const(v.to_bits())
    }
    /// Its value.
    #[inline]
    pub fn value(self) -> f64 {
        f64::from_bits(self.0)
    }
    /// True for `+0.0` only.
    #[inline]
    pub fn is_pos_zero(self) -> bool {
        self.0 == 0
    }
    /// True for `-0.0` only.
    #[inline]
    pub fn is_neg_zero(self) -> bool {
        self.0 == (-0.0f64).to_bits()
    }
}

/// Unary operations (graph-format.md, table "Nodes").
#[allow(missing_docs)]
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, PartialOrd, Ord)]
pub enum UnOp {
    Neg,
    Sq,
    Twice,
    Inv,
    Sqrt,
    Exp,
    Log,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Fabs,
    Sign,
    Floor,
    Ceil,
    Not,
}

/// Binary operations (graph-format.md, table "Nodes").
#[allow(missing_docs)]
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, PartialOrd, Ord)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    ConstPow,
    Atan2,
    Fmin,
    Fmax,
    Fmod,
    Copysign,
    Lt,
    Le,
    Eq,
    Ne,
    And,
    Or,
    IfElseZero,
}

impl UnOp {
    /// Every unary op.
    pub const ALL: [UnOp; 21] = [
        UnOp::Neg,
        UnOp::Sq,
        UnOp::Twice,
        UnOp::Inv,
        UnOp::Sqrt,
        UnOp::Exp,
        UnOp::Log,
        UnOp::Sin,
        UnOp::Cos,
        UnOp::Tan,
        UnOp::Asin,
        UnOp::Acos,
        UnOp::Atan,
        UnOp::Sinh,
        UnOp::Cosh,
        UnOp::Tanh,
        UnOp::Fabs,
        UnOp::Sign,
        UnOp::Floor,
        UnOp::Ceil,
        UnOp::Not,
    ];

    /// The JSON (CasADi) name.
    pub fn name(self) -> &'static str {
        match self {
            UnOp::Neg => "neg",
            UnOp::Sq => "sq",
            UnOp::Twice => "twice",
            UnOp::Inv => "inv",
            UnOp::Sqrt => "sqrt",
            UnOp::Exp => "exp",
            UnOp::Log => "log",
            UnOp::Sin => "sin",
            UnOp::Cos => "cos",
            UnOp::Tan => "tan",
            UnOp::Asin => "asin",
            UnOp::Acos => "acos",
            UnOp::Atan => "atan",
            UnOp::Sinh => "sinh",
            UnOp::Cosh => "cosh",
            UnOp::Tanh => "tanh",
            UnOp::Fabs => "fabs",
            UnOp::Sign => "sign",
            UnOp::Floor => "floor",
            UnOp::Ceil => "ceil",
            UnOp::Not => "not",
        }
    }

    /// The op of that JSON name.
    pub fn from_name(s: &str) -> Option<UnOp> {
        UnOp::ALL.iter().copied().find(|op| op.name() == s)
    }

    /// True for ops that call a math function (`libm`/`std`) rather than an arithmetic
    /// operator or a comparison.
    pub fn is_call(self) -> bool {
        !matches!(
            self,
            UnOp::Neg | UnOp::Sq | UnOp::Twice | UnOp::Inv | UnOp::Sign | UnOp::Not
        )
    }
}

impl BinOp {
    /// Every binary op.
    pub const ALL: [BinOp; 18] = [
        BinOp::Add,
        BinOp::Sub,
        BinOp::Mul,
        BinOp::Div,
        BinOp::Pow,
        BinOp::ConstPow,
        BinOp::Atan2,
        BinOp::Fmin,
        BinOp::Fmax,
        BinOp::Fmod,
        BinOp::Copysign,
        BinOp::Lt,
        BinOp::Le,
        BinOp::Eq,
        BinOp::Ne,
        BinOp::And,
        BinOp::Or,
        BinOp::IfElseZero,
    ];

    /// The JSON (CasADi) name.
    pub fn name(self) -> &'static str {
        match self {
            BinOp::Add => "add",
            BinOp::Sub => "sub",
            BinOp::Mul => "mul",
            BinOp::Div => "div",
            BinOp::Pow => "pow",
            BinOp::ConstPow => "constpow",
            BinOp::Atan2 => "atan2",
            BinOp::Fmin => "fmin",
            BinOp::Fmax => "fmax",
            BinOp::Fmod => "fmod",
            BinOp::Copysign => "copysign",
            BinOp::Lt => "lt",
            BinOp::Le => "le",
            BinOp::Eq => "eq",
            BinOp::Ne => "ne",
            BinOp::And => "and",
            BinOp::Or => "or",
            BinOp::IfElseZero => "if_else_zero",
        }
    }

    /// The op of that JSON name.
    pub fn from_name(s: &str) -> Option<BinOp> {
        BinOp::ALL.iter().copied().find(|op| op.name() == s)
    }

    /// True when `a op b` and `b op a` are the same IEEE value for every `a`, `b`
    /// (NaN payloads aside). `fmin`/`fmax` are left out: on `(-0, +0)` either may be returned.
    pub fn is_commutative(self) -> bool {
        matches!(
            self,
            BinOp::Add | BinOp::Mul | BinOp::Eq | BinOp::Ne | BinOp::And | BinOp::Or
        )
    }

    /// True for ops that call a math function (`libm`/`std`).
    pub fn is_call(self) -> bool {
        matches!(
            self,
            BinOp::Pow
                | BinOp::ConstPow
                | BinOp::Atan2
                | BinOp::Fmin
                | BinOp::Fmax
                | BinOp::Fmod
                | BinOp::Copysign
        )
    }
}

/// One node. Leaves are constants, state inputs, parameters and (after hoisting only)
/// hoisted values; operations refer to earlier nodes by [`Id`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A constant.
    Const(Const),
    /// The model's state input of this index (into [`Model::inputs`]).
    Input(u32),
    /// The model's parameter of this index (into [`Model::params`]).
    Param(u32),
    /// A hoisted, parameter-only value of this slot (into [`crate::Program::hoisted`]).
    Hoisted(u32),
    /// A unary operation.
    Unary(UnOp, Id),
    /// A binary operation.
    Binary(BinOp, Id, Id),
}

impl Node {
    /// True for constants, inputs, parameters and hoisted values.
    pub fn is_leaf(&self) -> bool {
        matches!(
            self,
            Node::Const(_) | Node::Input(_) | Node::Param(_) | Node::Hoisted(_)
        )
    }

    /// The children, in order.
    pub fn children(&self) -> impl Iterator<Item = Id> {
        let (a, b) = match *self {
            Node::Unary(_, a) => (Some(a), None),
            Node::Binary(_, a, b) => (Some(a), Some(b)),
            _ => (None, None),
        };
        a.into_iter().chain(b)
    }

    /// The same node with its children mapped by `f`.
    pub fn map_children(&self, mut f: impl FnMut(Id) -> Id) -> Node {
        match *self {
            Node::Unary(op, a) => Node::Unary(op, f(a)),
            Node::Binary(op, a, b) => {
                let a = f(a);
                Node::Binary(op, a, f(b))
            }
            leaf => leaf,
        }
    }

    /// True for an operation that counts in [`crate::OpCount::step_calls`].
    pub fn is_call(&self) -> bool {
        match self {
            Node::Unary(op, _) => op.is_call(),
            Node::Binary(op, _, _) => op.is_call(),
            _ => false,
        }
    }
}

/// A flat node list in which children come earlier.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
}

/// [`Graph::push`] refused a node: a child is not in the graph, or the graph is full.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct PushError;

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Graph { nodes: Vec::new() }
    }

    /// Appends `node` and returns its id. Refuses a node whose children are not already in
    /// this graph, so the "children earlier" invariant always holds.
    pub fn push(&mut self, node: Node) -> Result<Id, PushError> {
        let len = self.nodes.len();
        if node.children().any(|c| c.index() >= len) {
            return Err(PushError);
        }
        let id = u32::try_from(len).map_err(|_| PushError)?;
        self.nodes.push(node);
        Ok(Id(id))
    }

    /// The node of `id`, if it is in this graph.
    #[inline]
    pub fn get(&self, id: Id) -> Option<&Node> {
        self.nodes.get(id.index())
    }

    /// The id of position `i`, if there is such a node.
    pub fn id(&self, i: usize) -> Option<Id> {
        if i < self.nodes.len() {
            u32::try_from(i).ok().map(Id)
        } else {
            None
        }
    }

    /// The nodes, children before parents.
    #[inline]
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// `(id, node)` pairs in order.
    pub fn iter(&self) -> impl Iterator<Item = (Id, &Node)> {
        // The length fits u32: `push` refuses more.
        self.nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (Id(i as u32), n))
    }

    /// The number of nodes.
    #[inline]
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True if there is no node.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The number of operations (non-leaf nodes).
    pub fn op_count(&self) -> usize {
        self.nodes.iter().filter(|n| !n.is_leaf()).count()
    }

    /// How many times each node is used as an argument (not counting outputs).
    pub fn use_counts(&self) -> Vec<u32> {
        let mut uses = vec![0u32; self.nodes.len()];
        for n in &self.nodes {
            for c in n.children() {
                if let Some(u) = uses.get_mut(c.index()) {
                    *u = u.saturating_add(1);
                }
            }
        }
        uses
    }
}

impl core::ops::Index<Id> for Graph {
    type Output = Node;
    /// Ids come from this graph's `push`, so they are in range.
    #[inline]
    fn index(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }
}

/// A state input (top-level `inputs`).
#[derive(Clone, PartialEq, Debug)]
pub struct InputDecl {
    /// Name, a Rust identifier.
    pub name: String,
    /// Unit, free text.
    pub unit: String,
    /// One-line description.
    pub doc: String,
    /// The closed interval the checks sample.
    pub domain: [f64; 2],
}

/// `physical` or `gain`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum ParamKind {
    /// A physical constant.
    Physical,
    /// A design gain.
    Gain,
}

/// A parameter (top-level `parameters`).
#[derive(Clone, PartialEq, Debug)]
pub struct ParamDecl {
    /// Name, a Rust identifier (case kept: `R`, `K_v_hat`).
    pub name: String,
    /// Unit, free text.
    pub unit: String,
    /// One-line description.
    pub doc: String,
    /// The paper's simulation value.
    pub default: f64,
    /// Physical constant or gain.
    pub kind: ParamKind,
    /// The admissible values, which `Params::validate` and `idapbc verify` enforce.
    pub constraint: Constraint,
}

/// A parameter's admissible range (the JSON `constraint`; absent means [`Constraint::Any`]).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Constraint {
    /// Finite and > 0 (k, P, masses, lengths).
    Positive,
    /// Finite and ≥ 0 (damping gains, c1..c3, frictions).
    Nonnegative,
    /// Any finite value.
    Any,
}

impl Constraint {
    /// Whether `v` is admissible.
    pub fn holds(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Constraint::Positive => v > 0.0,
                Constraint::Nonnegative => v >= 0.0,
                Constraint::Any => true,
            }
    }

    /// What an admissible value is, for error messages.
    pub fn requirement(self) -> &'static str {
        match self {
            Constraint::Positive => "finite and > 0",
            Constraint::Nonnegative => "finite and >= 0",
            Constraint::Any => "finite",
        }
    }
}

/// A function's role.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Role {
    /// Plant and design quantities.
    Model,
    /// The control law.
    Control,
    /// A matching condition that must vanish.
    Residual,
    /// Other numerical design checks.
    Check,
}

impl Role {
    /// The JSON name.
    pub fn name(self) -> &'static str {
        match self {
            Role::Model => "model",
            Role::Control => "control",
            Role::Residual => "residual",
            Role::Check => "check",
        }
    }
}

/// The paper's convention or the first-principles one (spec, section 1).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Convention {
    /// `J/r`, `B/r`, `kt/R`: the paper's, the default.
    Paper,
    /// `J/r²`, `B/r²`, `kt/(R r)`.
    FirstPrinciples,
}

/// One output of a function: a `rows`×`cols` matrix of nodes, row-major.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Output {
    /// Name, a Rust identifier.
    pub name: String,
    /// Rows (≥ 1).
    pub rows: u32,
    /// Columns (≥ 1).
    pub cols: u32,
    /// `rows*cols` nodes, row-major.
    pub nodes: Vec<Id>,
}

/// A function: a self-contained graph with declared state inputs and named outputs.
#[derive(Clone, PartialEq, Debug)]
pub struct Function {
    /// Name, a Rust identifier (case kept).
    pub name: String,
    /// One line, for the generated doc comment.
    pub doc: String,
    /// The paper's equation number(s), e.g. `"(14)"`.
    pub equation: String,
    /// Its role.
    pub role: Role,
    /// The declared state inputs, as indices into [`Model::inputs`], in their order.
    pub inputs: Vec<u32>,
    /// The outputs, in order.
    pub outputs: Vec<Output>,
    /// The graph.
    pub graph: Graph,
    /// Its position in the JSON's `functions` (for error paths).
    pub json_index: usize,
    /// The number of nodes the JSON gave this function.
    pub json_nodes: usize,
}

impl Function {
    /// The JSON path of this function, `functions[i]`.
    pub fn json_path(&self) -> String {
        format!("functions[{}]", self.json_index)
    }

    /// The position of model input `global` among this function's inputs.
    pub fn input_position(&self, global: u32) -> Option<usize> {
        self.inputs.iter().position(|&g| g == global)
    }
}

/// Who wrote the file.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Generator {
    /// Design package name.
    pub name: String,
    /// Its version.
    pub version: String,
    /// The exact casadi version.
    pub casadi: String,
    /// SHA-256 of the design package's sources.
    pub script_sha256: String,
}

/// A whole model file, validated.
#[derive(Clone, PartialEq, Debug)]
pub struct Model {
    /// The model's name (`uips`).
    pub name: String,
    /// The convention.
    pub convention: Convention,
    /// Where the equations come from.
    pub spec: Option<String>,
    /// Who wrote the file.
    pub generator: Generator,
    /// State inputs, in canonical order.
    pub inputs: Vec<InputDecl>,
    /// Parameters.
    pub params: Vec<ParamDecl>,
    /// Functions.
    pub functions: Vec<Function>,
    /// Lower-case hex SHA-256 of the JSON bytes.
    pub sha256: String,
}

impl Model {
    /// The function of that name.
    pub fn function(&self, name: &str) -> Option<&Function> {
        self.functions.iter().find(|f| f.name == name)
    }

    /// The parameter defaults, in order.
    pub fn default_params(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.default).collect()
    }
}

impl Graph {
    /// Appends a node whose children a pass has just taken from this graph. Passes never
    /// produce more than twice the nodes of a validated graph, so the length fits.
    #[inline]
    pub(crate) fn push_trusted(&mut self, node: Node) -> Id {
        debug_assert!(node.children().all(|c| c.index() < self.nodes.len()));
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(node);
        id
    }
}
