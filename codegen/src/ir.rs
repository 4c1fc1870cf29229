//! The core IR, independent of serde.
//!
//! A [`Graph`] is a flat list of [`Node`]s in which every child comes earlier than its parent
//! (the shape of egg's `RecExpr`). Nodes are named by [`Id`], a typed index that only a
//! [`Graph`] hands out, so a well-formed graph is well-formed by construction: [`Graph::push`]
//! refuses a node whose children are not already in the graph.
//!
//! The leaves name the model's inputs and parameters and the hoisted values by typed indices
//! too ([`InputId`], [`ParamId`], [`Slot`]), in the style of `cranelift-entity`: only a
//! [`Model`] hands out input and parameter ids ([`Model::input_ids`], [`Model::input_id`], …)
//! and only hoisting hands out slots, so a lookup by id ([`Model::input`], [`Model::param`],
//! [`crate::Program::slot`]) cannot miss and has no error path. (An id used with another model
//! than the one that made it is a caller's bug, like an [`Id`] of another graph.)

use core::fmt;
use std::collections::BTreeMap;

use crate::interface::{self, Interface};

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

/// Defines a typed index that only this crate constructs.
macro_rules! entity {
    ($(#[$m:meta])* $name:ident, $prefix:literal) => {
        $(#[$m])*
        #[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
        pub struct $name(u32);

        impl $name {
            /// The position in the list this id indexes.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }

            /// The id of position `i`. Crate-private: ids are handed out by the model (or by
            /// hoisting), which checked that `i` fits `u32` and is in range.
            #[inline]
            pub(crate) fn new(i: usize) -> Self {
                $name(i as u32)
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, concat!($prefix, "{}"), self.0)
            }
        }
    };
}

entity!(
    /// A state input of a [`Model`]: an index into [`Model::inputs`], handed out by the model.
    InputId,
    "input"
);
entity!(
    /// A parameter of a [`Model`]: an index into [`Model::params`], handed out by the model.
    ParamId,
    "param"
);
entity!(
    /// A function of a [`Model`]: an index into [`Model::functions`], handed out by the model.
    FunctionId,
    "function"
);
entity!(
    /// A hoisted value: an index into [`crate::Program::hoisted`] (the generated field
    /// `h<k>`), handed out by [`crate::passes::hoist`].
    Slot,
    "h"
);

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

/// A math function that an op calls: its name in the `libm` crate and its form in `std`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct MathFn {
    /// The `libm` function of `f64` (`sqrt`; the `f32` one adds `f`: `sqrtf`).
    pub libm: &'static str,
    /// What `std` calls it.
    pub std: StdMath,
}

/// A math function in `std`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum StdMath {
    /// The inherent method of `f64`/`f32` of that name (`sqrt`, `ln`, `abs`, `powf`, …).
    Method(&'static str),
    /// The `%` operator (C's `fmod`: `std` has no method of that name).
    Rem,
    /// No stable `std` method (`erf`: `f64::erf` is unstable): `libm`'s function even with
    /// `Math::Std`, so such code needs the `libm` crate.
    Libm,
}

/// The op table: one row per op, from which the enums, `ALL`, `name`, `from_name`, `kind`
/// and `is_call` all come. A row is `Variant = "json name", kind, "doc";` with `kind` either
/// `arith` (an operator or a comparison, emitted inline) or `math("libm", std)` (a call;
/// `std` is the name of the inherent method, `rem` for the `%` operator, or `libm` where `std`
/// has no stable method).
macro_rules! op_table {
    (
        $(#[$m:meta])*
        enum $Op:ident, kind $Kind:ident, arith $Arith:ident, arity $arity:literal {
            $( $V:ident = $name:literal, $k:ident $(($libm:literal, $std:tt))?, $doc:literal; )*
        }
    ) => {
        $(#[$m])*
        #[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, PartialOrd, Ord)]
        pub enum $Op {
            $( #[doc = concat!("`", $name, "`: ", $doc)] $V, )*
        }

        op_table!(@arith $Op $Arith [] $( ($V $k $name) )*);

        /// What emitting an op takes: inline arithmetic, or a call of a math function.
        #[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
        pub enum $Kind {
            /// An operator or comparison.
            Arith($Arith),
            /// A call.
            Math(MathFn),
        }

        impl $Op {
            /// Every op of this arity, in the order of the table of graph-format.md.
            pub const ALL: [$Op; [$(stringify!($V)),*].len()] = [$($Op::$V),*];

            /// The number of arguments.
            pub const ARITY: usize = $arity;

            /// The JSON (CasADi) name.
            pub fn name(self) -> &'static str {
                match self {
                    $( $Op::$V => $name, )*
                }
            }

            /// The op of that JSON name.
            pub fn from_name(s: &str) -> Option<$Op> {
                match s {
                    $( $name => Some($Op::$V), )*
                    _ => None,
                }
            }

            /// Inline arithmetic or a math-function call.
            pub fn kind(self) -> $Kind {
                match self {
                    $( $Op::$V => op_table!(@kind $Kind $Arith $V $k $(($libm, $std))?), )*
                }
            }

            /// True for ops that call a math function (`libm`/`std`) rather than an
            /// arithmetic operator or a comparison.
            pub fn is_call(self) -> bool {
                matches!(self.kind(), $Kind::Math(_))
            }
        }
    };
    // The `arith` rows, as their own enum (a tt-muncher: filter the rows by kind).
    (@arith $Op:ident $Arith:ident [$($acc:tt)*]) => {
        #[doc = concat!("The [`", stringify!($Op), "`]s that are inline arithmetic.")]
        #[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
        pub enum $Arith { $($acc)* }
    };
    (@arith $Op:ident $Arith:ident [$($acc:tt)*] ($V:ident arith $name:literal) $($rest:tt)*) => {
        op_table!(@arith $Op $Arith [$($acc)* #[doc = concat!("`", $name, "`")] $V,] $($rest)*);
    };
    (@arith $Op:ident $Arith:ident [$($acc:tt)*] ($V:ident math $name:literal) $($rest:tt)*) => {
        op_table!(@arith $Op $Arith [$($acc)*] $($rest)*);
    };
    (@kind $Kind:ident $Arith:ident $V:ident arith) => {
        $Kind::Arith($Arith::$V)
    };
    (@kind $Kind:ident $Arith:ident $V:ident math ($libm:literal, $std:tt)) => {
        $Kind::Math(MathFn { libm: $libm, std: op_table!(@std $std) })
    };
    (@std rem) => {
        StdMath::Rem
    };
    (@std libm) => {
        StdMath::Libm
    };
    (@std $s:literal) => {
        StdMath::Method($s)
    };
}

op_table! {
    /// Unary operations (graph-format.md, table "Nodes").
    enum UnOp, kind UnKind, arith UnArith, arity 1 {
        Neg = "neg", arith, "−a";
        Sq = "sq", arith, "a·a";
        Twice = "twice", arith, "2a (a + a)";
        Inv = "inv", arith, "1/a";
        Sqrt = "sqrt", math("sqrt", "sqrt"), "√a";
        Exp = "exp", math("exp", "exp"), "eᵃ";
        Log = "log", math("log", "ln"), "natural logarithm";
        Sin = "sin", math("sin", "sin"), "sine";
        Cos = "cos", math("cos", "cos"), "cosine";
        Tan = "tan", math("tan", "tan"), "tangent";
        Asin = "asin", math("asin", "asin"), "arc sine";
        Acos = "acos", math("acos", "acos"), "arc cosine";
        Atan = "atan", math("atan", "atan"), "arc tangent";
        Sinh = "sinh", math("sinh", "sinh"), "hyperbolic sine";
        Cosh = "cosh", math("cosh", "cosh"), "hyperbolic cosine";
        Tanh = "tanh", math("tanh", "tanh"), "hyperbolic tangent";
        Fabs = "fabs", math("fabs", "abs"), "|a|";
        Sign = "sign", arith, "−1, 0 or 1 (±0 and NaN pass through)";
        Floor = "floor", math("floor", "floor"), "⌊a⌋";
        Ceil = "ceil", math("ceil", "ceil"), "⌈a⌉";
        Not = "not", arith, "1 if a = 0, else 0";
        Asinh = "asinh", math("asinh", "asinh"), "inverse hyperbolic sine";
        Acosh = "acosh", math("acosh", "acosh"), "inverse hyperbolic cosine (a ≥ 1)";
        Atanh = "atanh", math("atanh", "atanh"), "inverse hyperbolic tangent (|a| < 1)";
        Log1p = "log1p", math("log1p", "ln_1p"), "ln(1 + a), accurate near a = 0 (a > −1)";
        Expm1 = "expm1", math("expm1", "exp_m1"), "eᵃ − 1, accurate near a = 0";
        Erf = "erf", math("erf", libm), "the error function";
    }
}

op_table! {
    /// Binary operations (graph-format.md, table "Nodes").
    enum BinOp, kind BinKind, arith BinArith, arity 2 {
        Add = "add", arith, "a + b";
        Sub = "sub", arith, "a − b";
        Mul = "mul", arith, "a·b";
        Div = "div", arith, "a/b";
        Pow = "pow", math("pow", "powf"), "aᵇ";
        ConstPow = "constpow", math("pow", "powf"), "aᵇ, b a `const` node";
        Atan2 = "atan2", math("atan2", "atan2"), "atan2(a, b)";
        Fmin = "fmin", math("fmin", "min"), "the smaller";
        Fmax = "fmax", math("fmax", "max"), "the larger";
        Fmod = "fmod", math("fmod", rem), "C's fmod (truncated remainder)";
        Copysign = "copysign", math("copysign", "copysign"), "|a| with the sign of b";
        Lt = "lt", arith, "1 if a < b, else 0";
        Le = "le", arith, "1 if a ≤ b, else 0";
        Eq = "eq", arith, "1 if a = b, else 0";
        Ne = "ne", arith, "1 if a ≠ b, else 0";
        And = "and", arith, "1 if a ≠ 0 and b ≠ 0, else 0";
        Or = "or", arith, "1 if a ≠ 0 or b ≠ 0, else 0";
        IfElseZero = "if_else_zero", arith, "b if a ≠ 0, else 0";
        Hypot = "hypot", math("hypot", "hypot"), "√(a² + b²), without overflow or underflow";
    }
}

impl BinOp {
    /// True when `a op b` and `b op a` are the same IEEE value for every `a`, `b`
    /// (NaN payloads aside). `fmin`/`fmax` are left out: on `(-0, +0)` either may be returned.
    pub fn is_commutative(self) -> bool {
        matches!(
            self,
            BinOp::Add | BinOp::Mul | BinOp::Eq | BinOp::Ne | BinOp::And | BinOp::Or
        )
    }
}

/// An op of either arity, looked up by its JSON name.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Op {
    /// A unary op.
    Unary(UnOp),
    /// A binary op.
    Binary(BinOp),
}

impl Op {
    /// The op of that JSON name (`const`, `input` and `param` are leaves, not ops).
    pub fn from_name(s: &str) -> Option<Op> {
        UnOp::from_name(s)
            .map(Op::Unary)
            .or_else(|| BinOp::from_name(s).map(Op::Binary))
    }

    /// The number of arguments.
    pub fn arity(self) -> usize {
        match self {
            Op::Unary(_) => UnOp::ARITY,
            Op::Binary(_) => BinOp::ARITY,
        }
    }
}

/// One node. Leaves are constants, state inputs, parameters and (after hoisting only)
/// hoisted values; operations refer to earlier nodes by [`Id`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A constant.
    Const(Const),
    /// A state input of the model.
    Input(InputId),
    /// A parameter of the model.
    Param(ParamId),
    /// A hoisted, parameter-only value (after [`crate::passes::hoist`] only).
    Hoisted(Slot),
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

/// What a state input is, for the standard interface (graph-format.md, "Roles").
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum InputRole {
    /// A configuration coordinate (`q`).
    Q,
    /// The rate of a configuration coordinate (`q_dot`), in the order of the `q` inputs.
    QDot,
    /// The iIDA-PBC integral state ζ (`zeta`).
    Zeta,
    /// The constant matched disturbance (`d`).
    D,
}

impl InputRole {
    /// Every input role.
    pub const ALL: [InputRole; 4] = [InputRole::Q, InputRole::QDot, InputRole::Zeta, InputRole::D];

    /// The JSON name ([`interface::role`]).
    pub fn name(self) -> &'static str {
        match self {
            InputRole::Q => interface::role::Q,
            InputRole::QDot => interface::role::Q_DOT,
            InputRole::Zeta => interface::role::ZETA,
            InputRole::D => interface::role::D,
        }
    }

    /// True for the roles of the state vector (`q` and `q_dot`).
    pub fn is_state(self) -> bool {
        matches!(self, InputRole::Q | InputRole::QDot)
    }
}

/// What a parameter is, for the standard interface.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum ParamRole {
    /// An iIDA-PBC gain (c1, c2, c3): all of them 0 is plain IDA-PBC.
    Integral,
    /// A gain of the swing-up (`swingup`, docs/math/swingup.md).
    SwingUp,
}

impl ParamRole {
    /// The JSON name ([`interface::role::INTEGRAL`]).
    pub fn name(self) -> &'static str {
        match self {
            ParamRole::Integral => interface::role::INTEGRAL,
            ParamRole::SwingUp => interface::role::SWINGUP,
        }
    }
}

/// A state input (top-level `inputs`).
#[derive(Clone, PartialEq, Debug)]
pub struct InputDecl {
    /// Name, a Rust identifier.
    pub name: String,
    /// How a reader writes it (`θ`, `θ̇`), for tables and axes, if the model gives it.
    pub symbol: Option<String>,
    /// Unit, free text.
    pub unit: String,
    /// One-line description.
    pub doc: String,
    /// The closed interval the checks sample (`domain[0] <= domain[1]`).
    pub domain: [f64; 2],
    /// Its role, if the model declares roles (on every input or on none).
    pub role: Option<InputRole>,
    /// The law is certified only inside `domain`, and the controllers refuse a state outside
    /// it (only a `q` or `q_dot` input can be guarded).
    pub guarded: bool,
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
    /// Its role, if any.
    pub role: Option<ParamRole>,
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

/// How the design engine proved a residual function identically zero (the JSON's optional
/// `identically_zero`, graph-format.md "Residual functions").
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum ZeroProof {
    /// Every entry of `residual` is a structural zero of CasADi's expression graph.
    Structural,
    /// sympy simplified every entry of `residual` to 0.
    Sympy,
    /// sympy simplified every entry of `residual` to 0 with every parameter at its default
    /// (as the exact rational of its `f64`) but those of the damping `D`, kept symbolic: an
    /// identity in the inputs and the friction at the other defaults only, for a residual too
    /// large to simplify with all its parameters symbolic.
    SympyAtDefaults,
}

impl ZeroProof {
    /// The JSON name.
    pub fn name(self) -> &'static str {
        match self {
            ZeroProof::Structural => "structural",
            ZeroProof::Sympy => "sympy",
            ZeroProof::SympyAtDefaults => "sympy_defaults",
        }
    }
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
    /// Unit, free text, if the JSON gives one.
    pub unit: Option<String>,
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
    /// For a residual function only: how the design engine proved every entry of its
    /// `residual` output identically zero, if it did (`idapbc verify --certify` reports it).
    pub identically_zero: Option<ZeroProof>,
    /// For a residual with `identically_zero`: the graphs its identity is composed of (itself
    /// first), each with the content hash the design recorded (graph-format.md, "Proof
    /// records"). Resolved at parse time: every id names a function of the model.
    pub covers: Vec<(FunctionId, String)>,
    /// The content hash the design recorded for this graph, if any.
    pub sha256: Option<String>,
    /// The declared state inputs, in the model's order.
    pub inputs: Vec<InputId>,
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

    /// The content hash of this graph as `model` declares it: name, inputs, nodes (a constant
    /// by its IEEE bits) and outputs, one line each (graph-format.md, "Proof records"; the
    /// design's `export.graph_sha256` writes the same). A proof is taken only for the graph
    /// whose hash it records.
    pub fn content_sha256(&self, model: &Model) -> String {
        use std::fmt::Write as _;
        let mut t = String::new();
        let _ = writeln!(t, "function {}", self.name);
        let names: Vec<&str> = self
            .inputs
            .iter()
            .map(|&i| model.input(i).name.as_str())
            .collect();
        let _ = writeln!(t, "inputs {}", names.join(" "));
        for n in self.graph.nodes() {
            let _ = match *n {
                Node::Const(c) => writeln!(t, "const {:016x}", c.value().to_bits()),
                Node::Input(i) => writeln!(t, "input {}", model.input(i).name),
                Node::Param(p) => writeln!(t, "param {}", model.param(p).name),
                Node::Hoisted(h) => writeln!(t, "hoisted {}", h.index()),
                Node::Unary(op, a) => writeln!(t, "{} {}", op.name(), a.index()),
                Node::Binary(op, a, b) => writeln!(t, "{} {} {}", op.name(), a.index(), b.index()),
            };
        }
        for o in &self.outputs {
            let ids: String = o.nodes.iter().map(|i| format!(" {}", i.index())).collect();
            let _ = writeln!(t, "output {} {} {}{ids}", o.name, o.rows, o.cols);
        }
        crate::schema::sha256_hex(t.as_bytes())
    }

    /// The position of model input `input` among this function's inputs, if it declares it.
    pub fn input_position(&self, input: InputId) -> Option<usize> {
        self.inputs.iter().position(|&g| g == input)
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
    /// The design's model options (`{"convention": "paper"}`; may be empty).
    pub options: BTreeMap<String, String>,
    /// Where the equations come from.
    pub spec: Option<String>,
    /// Who wrote the file.
    pub generator: Generator,
    /// State inputs, in canonical order. Indexed by [`InputId`] ([`Model::input`]).
    pub inputs: Vec<InputDecl>,
    /// Parameters. Indexed by [`ParamId`] ([`Model::param`]).
    pub params: Vec<ParamDecl>,
    /// Functions.
    pub functions: Vec<Function>,
    /// The standard interface, when the inputs declare roles (see [`crate::interface`]).
    pub interface: Option<Interface>,
    /// The hardware the firmware runs on, if the design module declares it.
    pub rig: Option<Rig>,
    /// Lower-case hex SHA-256 of the JSON bytes.
    pub sha256: String,
}

/// A model file's `rig` (graph-format.md, "Rig"), checked at parse time: one entry per
/// configuration coordinate in the state's order, every number finite and positive.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    /// What it is, in words.
    pub what: String,
    /// The H-bridge supply (V), also the firmware's saturation.
    pub supply: f64,
    /// The control rate (Hz).
    pub rate_hz: f64,
    /// Encoder counts per revolution of each coordinate.
    pub counts_per_rev: Vec<u32>,
    /// What one revolution measures on each coordinate (2π for an angle).
    pub per_rev: Vec<f64>,
    /// The largest plausible rate of each coordinate (SI units per second).
    pub max_rate: Vec<f64>,
    /// The motor's dead zone (V), if it has one.
    pub dead_zone: Option<f64>,
}

impl Model {
    /// The function of that name.
    pub fn function(&self, name: &str) -> Option<&Function> {
        self.functions.iter().find(|f| f.name == name)
    }

    /// The function of that id.
    pub fn function_by_id(&self, id: FunctionId) -> &Function {
        &self.functions[id.index()]
    }

    /// The id of the function of that name.
    pub fn function_id(&self, name: &str) -> Option<FunctionId> {
        self.functions
            .iter()
            .position(|f| f.name == name)
            .map(FunctionId::new)
    }

    /// The parameter defaults, in order.
    pub fn default_params(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.default).collect()
    }

    /// The declaration of input `id` (an id this model handed out).
    #[inline]
    pub fn input(&self, id: InputId) -> &InputDecl {
        &self.inputs[id.index()]
    }

    /// The declaration of parameter `id` (an id this model handed out).
    #[inline]
    pub fn param(&self, id: ParamId) -> &ParamDecl {
        &self.params[id.index()]
    }

    /// The ids of the inputs, in order, with their declarations.
    pub fn input_ids(&self) -> impl Iterator<Item = (InputId, &InputDecl)> {
        // `parse` refuses more than u32::MAX inputs, so every position fits an id.
        self.inputs
            .iter()
            .enumerate()
            .map(|(i, d)| (InputId::new(i), d))
    }

    /// The ids of the parameters, in order, with their declarations.
    pub fn param_ids(&self) -> impl Iterator<Item = (ParamId, &ParamDecl)> {
        self.params
            .iter()
            .enumerate()
            .map(|(i, d)| (ParamId::new(i), d))
    }

    /// The input of that name.
    pub fn input_id(&self, name: &str) -> Option<InputId> {
        self.input_ids()
            .find(|(_, d)| d.name == name)
            .map(|(id, _)| id)
    }

    /// The parameter of that name.
    pub fn param_id(&self, name: &str) -> Option<ParamId> {
        self.param_ids()
            .find(|(_, d)| d.name == name)
            .map(|(id, _)| id)
    }
}

impl Graph {
    /// Appends a node whose children are already in this graph (a pass has just taken them
    /// from it, or the boundary has just checked them), without checking again. The length
    /// fits `u32`: the boundary refuses larger functions, and passes never produce more than
    /// twice the nodes of a validated graph.
    #[inline]
    pub(crate) fn push_trusted(&mut self, node: Node) -> Id {
        debug_assert!(node.children().all(|c| c.index() < self.nodes.len()));
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(node);
        id
    }
}

#[cfg(test)]
mod tests {
    use super::{BinKind, BinOp, Op, StdMath, UnKind, UnOp};

    #[test]
    fn the_op_table_round_trips_and_has_unique_names() {
        let mut names = std::collections::BTreeSet::new();
        for op in UnOp::ALL {
            assert_eq!(UnOp::from_name(op.name()), Some(op));
            assert_eq!(Op::from_name(op.name()), Some(Op::Unary(op)));
            assert!(names.insert(op.name()), "{} twice", op.name());
        }
        for op in BinOp::ALL {
            assert_eq!(BinOp::from_name(op.name()), Some(op));
            assert_eq!(Op::from_name(op.name()), Some(Op::Binary(op)));
            assert!(names.insert(op.name()), "{} twice", op.name());
        }
        assert_eq!((UnOp::ALL.len(), BinOp::ALL.len()), (27, 19));
        for leaf in ["const", "input", "param", "cosine", ""] {
            assert_eq!(Op::from_name(leaf), None);
        }
        assert_eq!(Op::from_name("sin").map(Op::arity), Some(1));
        assert_eq!(Op::from_name("atan2").map(Op::arity), Some(2));
    }

    #[test]
    fn calls_are_the_math_functions_and_their_names_are_identifiers() {
        let ident = |s: &str| syn::parse_str::<proc_macro2::Ident>(s).is_ok();
        let un_calls: Vec<&str> = UnOp::ALL
            .iter()
            .filter(|o| o.is_call())
            .map(|o| o.name())
            .collect();
        assert_eq!(
            un_calls,
            [
                "sqrt", "exp", "log", "sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh",
                "tanh", "fabs", "floor", "ceil", "asinh", "acosh", "atanh", "log1p", "expm1",
                "erf"
            ]
        );
        let bin_calls: Vec<&str> = BinOp::ALL
            .iter()
            .filter(|o| o.is_call())
            .map(|o| o.name())
            .collect();
        assert_eq!(
            bin_calls,
            ["pow", "constpow", "atan2", "fmin", "fmax", "fmod", "copysign", "hypot"]
        );
        let maths = UnOp::ALL
            .iter()
            .filter_map(|o| match o.kind() {
                UnKind::Math(m) => Some(m),
                UnKind::Arith(_) => None,
            })
            .chain(BinOp::ALL.iter().filter_map(|o| match o.kind() {
                BinKind::Math(m) => Some(m),
                BinKind::Arith(_) => None,
            }));
        for m in maths {
            assert!(ident(m.libm) && ident(&format!("{}f", m.libm)), "{m:?}");
            match m.std {
                StdMath::Method(s) => assert!(ident(s), "{m:?}"),
                StdMath::Rem => assert_eq!(m.libm, "fmod"),
                StdMath::Libm => assert_eq!(m.libm, "erf"),
            }
        }
    }
}
