//! Prints the enclosures of `idapbc_verify::interval`, for `verify/oracle/enclosures.py`
//! (the mpmath oracle of `scripts/test.sh`). Reads lines `op lo hi [lo2 hi2 | n]` on stdin
//! and writes `lo hi` per line, each bound the shortest decimal that reads back as the same
//! `f64`.

use std::io::{BufRead, Write};

use idapbc_verify::Interval;

fn main() {
    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout());
    for line in stdin.lock().lines() {
        let line = line.expect("stdin");
        let w: Vec<&str> = line.split_whitespace().collect();
        let num = |i: usize| -> f64 { w[i].parse().expect("a number") };
        let x = Interval::new(num(1), num(2));
        let y = || Interval::new(num(3), num(4));
        let r = match w[0] {
            "add" => x.add(y()),
            "sub" => x.sub(y()),
            "mul" => x.mul(y()),
            "div" => x.div(y()),
            "pow" => x.pow(y()),
            "powi" => x.powi(w[3].parse().expect("an integer")),
            "sq" => x.sq(),
            "inv" => x.inv(),
            "sqrt" => x.sqrt(),
            "exp" => x.exp(),
            "log" => x.log(),
            "sin" => x.sin(),
            "cos" => x.cos(),
            "tan" => x.tan(),
            "asin" => x.asin(),
            "acos" => x.acos(),
            "atan" => x.atan(),
            "sinh" => x.sinh(),
            "cosh" => x.cosh(),
            "tanh" => x.tanh(),
            "abs" => x.abs(),
            "asinh" => x.asinh(),
            "acosh" => x.acosh(),
            "atanh" => x.atanh(),
            "log1p" => x.log1p(),
            "expm1" => x.expm1(),
            "erf" => x.erf(),
            "hypot" => x.hypot(y()),
            other => panic!("unknown op {other}"),
        };
        writeln!(out, "{:?} {:?}", r.lo, r.hi).expect("stdout");
    }
}
