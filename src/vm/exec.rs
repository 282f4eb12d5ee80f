//! vm/exec: a whole program prepared for one engine, the interpreter or the JIT.
//!
//! Owns: [`Engine`] (which executes: `vm` the interpreter, the reference; `jit` native code
//! from Cranelift, the default where the crate was built with the `jit` feature) and
//! [`Executable`] (the init, stage, post, probe and event blocks prepared once, shared by
//! every run of the same code; the JIT's constants are slots, so one executable serves any
//! constant table). The JIT falls back to the interpreter, saying why, when the crate was
//! built without it or the machine is not one Cranelift supports.

use super::Prepared;
use crate::ir::program::{Block, Program};

/// Which engine executes a program's blocks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Engine {
    /// The interpreter (`vm/code.rs`): the reference.
    Vm,
    /// Native code compiled with Cranelift, bit-identical to the interpreter.
    Jit,
}

impl Default for Engine {
    /// The JIT where the crate has it, else the interpreter.
    fn default() -> Engine {
        if Engine::JIT_BUILT {
            Engine::Jit
        } else {
            Engine::Vm
        }
    }
}

impl Engine {
    /// Whether this build has the JIT (the `jit` cargo feature).
    pub const JIT_BUILT: bool = cfg!(feature = "jit");

    /// The engines' names, as `--engine` takes them.
    pub const NAMES: [&'static str; 2] = ["vm", "jit"];

    /// The name (`vm`, `jit`).
    pub fn name(self) -> &'static str {
        match self {
            Engine::Vm => "vm",
            Engine::Jit => "jit",
        }
    }

    /// Whether the JIT can run here: this build has it and Cranelift supports the machine.
    pub fn jit_available() -> Result<(), String> {
        #[cfg(feature = "jit")]
        return super::jit::host_supported().map_err(|e| e.to_string());
        #[cfg(not(feature = "jit"))]
        Err("this tensile was built without the `jit` feature".to_string())
    }

    /// The engine of a name (`vm`, `jit`).
    pub fn parse(s: &str) -> Option<Engine> {
        match s {
            "vm" => Some(Engine::Vm),
            "jit" => Some(Engine::Jit),
            _ => None,
        }
    }
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Every block of a program, prepared for one engine.
#[derive(Clone, Debug)]
pub struct Executable {
    /// Init, stage, post, probe.
    pub(crate) blocks: [Prepared; 4],
    /// Each event's fire block.
    pub(crate) fire: Vec<Prepared>,
    engine: Engine,
    requested: Engine,
    fallback: Option<String>,
    /// Instruction counts of the blocks (init, stage, post, probe, fires), to check that a
    /// program is the one this was prepared from.
    sizes: Vec<usize>,
}

fn blocks(p: &Program) -> Vec<&Block> {
    [&p.init, &p.stage, &p.post, &p.probe].into_iter().chain(p.events.iter().map(|e| &e.fire)).collect()
}

impl Executable {
    /// Prepares every block of `p` for `engine` (the interpreter when the JIT is not
    /// available: see [`Executable::fallback`]).
    pub fn new(p: &Program, engine: Engine) -> Executable {
        let sizes = blocks(p).iter().map(|b| b.code.len()).collect();
        if engine == Engine::Jit {
            match native(p) {
                Ok(e) => return Executable { sizes, ..e },
                Err(why) => {
                    let vm = Executable::interpreted(p, sizes);
                    return Executable { fallback: Some(why), requested: Engine::Jit, ..vm };
                }
            }
        }
        Executable::interpreted(p, sizes)
    }

    fn interpreted(p: &Program, sizes: Vec<usize>) -> Executable {
        let mut all = blocks(p).into_iter().map(Prepared::new);
        let blocks = std::array::from_fn(|_| all.next().unwrap_or_default());
        Executable { blocks, fire: all.collect(), engine: Engine::Vm, requested: Engine::Vm, fallback: None, sizes }
    }

    /// The engine that runs the blocks.
    pub fn engine(&self) -> Engine {
        self.engine
    }

    /// The engine asked for.
    pub fn requested(&self) -> Engine {
        self.requested
    }

    /// Why the JIT was asked for but the interpreter runs.
    pub fn fallback(&self) -> Option<&str> {
        self.fallback.as_deref()
    }

    /// Whether `p` has the blocks this was prepared from (same instruction counts; any
    /// constant table).
    pub fn fits(&self, p: &Program) -> bool {
        blocks(p).iter().map(|b| b.code.len()).eq(self.sizes.iter().copied())
    }
}

/// The blocks run at every step (stage, post, probe) compiled by the JIT, in one module; the
/// ones run once or rarely (init, the events' fire blocks) stay interpreted, where they cost
/// less than their compilation.
#[cfg(feature = "jit")]
fn native(p: &Program) -> Result<Executable, String> {
    let hot = [&p.stage, &p.post, &p.probe];
    let segs: Vec<Vec<_>> = hot.iter().map(|b| super::segments(b).into_iter().map(|(c, _)| c).collect()).collect();
    let flat: Vec<_> = segs.iter().flatten().copied().collect();
    let mut fns = super::jit::compile(&flat).map_err(|e| e.to_string())?.into_iter();
    let mut hot = hot.iter().zip(&segs).map(|(b, s)| Prepared::native(b, fns.by_ref().take(s.len())));
    let mut next = || hot.next().unwrap_or_default();
    let blocks = [Prepared::new(&p.init), next(), next(), next()];
    let fire = p.events.iter().map(|e| Prepared::new(&e.fire)).collect();
    let (engine, requested) = (Engine::Jit, Engine::Jit);
    Ok(Executable { blocks, fire, engine, requested, fallback: None, sizes: Vec::new() })
}

#[cfg(not(feature = "jit"))]
fn native(_: &Program) -> Result<Executable, String> {
    Err("this tensile was built without the `jit` feature".to_string())
}
