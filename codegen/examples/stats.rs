//! Prints the generated code or the op counts of a model file.
//!
//! `cargo run -p idapbc-codegen --example stats -- <model.json> [rust|rust32|render|hoisted|counts]`

use idapbc_codegen::{
    compile, emit_file, op_count, parse, render, CompileOptions, EmitOptions, Float,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: stats <model.json> [rust|rust32|render|hoisted|counts]")?;
    let what = args.next().unwrap_or_else(|| "counts".into());
    let bytes = std::fs::read(&path)?;
    let model = parse(&bytes)?;
    let program = compile(&model, &CompileOptions::default())?;
    match what.as_str() {
        "rust" => print!("{}", emit_file(&program, &EmitOptions::default())?),
        "rust32" => print!(
            "{}",
            emit_file(
                &program,
                &EmitOptions {
                    float: Float::F32,
                    ..EmitOptions::default()
                }
            )?
        ),
        "render" => {
            for f in &program.optimized {
                println!("{}", render(&program.model, f));
            }
        }
        "hoisted" => print!("{}", idapbc_codegen::render_program(&program)),
        _ => {
            let json_nodes: usize = model.functions.iter().map(|f| f.json_nodes).sum();
            println!(
                "model {}: {} functions, {} JSON nodes; prelude {} ops, {} hoisted values",
                model.name,
                model.functions.len(),
                json_nodes,
                program.prelude.op_count(),
                program.hoisted.len()
            );
            println!(
                "{:<18} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}",
                "function", "nodes", "ops", "opt", "h.val", "h.ops", "step", "calls"
            );
            for f in &program.functions {
                if let Some(c) = op_count(&program, &f.name) {
                    println!(
                        "{:<18} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}",
                        f.name,
                        c.json_nodes,
                        c.json_ops,
                        c.optimized_ops,
                        c.hoisted_values,
                        c.hoisted_ops,
                        c.step_ops,
                        c.step_calls
                    );
                }
            }
        }
    }
    Ok(())
}
