//! vm/jit: instruction lists compiled to native code with Cranelift (the `jit` feature).
//!
//! Owns: the native module of a set of code segments ([`compile`]: one function
//! `extern "C" fn(*mut f64)` per segment, over the slot array, its results bit-identical to
//! the interpreter's, see [`lower`]), the native function with the slot count it needs
//! ([`NativeFn`], which asserts the slot array's length before every call, as `Code::run`
//! does), and the executable memory, freed when the last function that lives in it is
//! dropped ([`Memory`]). A target Cranelift does not support is a [`JitError`], and the
//! caller runs the interpreter instead.

mod calls;
mod lower;
#[cfg(test)]
mod tests;

use crate::ir::program::Instr;
use cranelift_codegen::ir::{AbiParam, UserFuncName};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::FunctionBuilderContext;
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, FuncId, Module};
use std::sync::{Arc, Mutex};

/// Why code could not be compiled natively.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JitError {
    /// Cranelift does not support this machine.
    #[error("the JIT does not support this machine: {0}")]
    Target(String),
    /// The code generator failed.
    #[error("the JIT failed: {0}")]
    Codegen(String),
    /// A slot beyond the reach of a 32-bit offset.
    #[error("the JIT addresses at most 2^28 slots, the program has {0}")]
    TooLarge(usize),
}

/// The executable memory of one [`compile`]: freed when dropped, which happens after the
/// last [`NativeFn`] into it is gone (each holds an `Arc`).
pub struct Memory(Mutex<Option<JITModule>>);

impl Drop for Memory {
    fn drop(&mut self) {
        let module = self.0.get_mut().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(m) = module {
            // SAFETY: no function of the module can run any more: each `NativeFn` holds an
            // `Arc` to this memory, and this is the last one.
            unsafe { m.free_memory() };
        }
    }
}

impl std::fmt::Debug for Memory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("jit::Memory")
    }
}

/// A compiled segment: native functions over slots `0..need`, run in order (a long segment
/// is compiled in chunks of at most [`CHUNK`] instructions, so compile time stays linear).
#[derive(Clone, Debug)]
pub struct NativeFn {
    fns: Vec<unsafe extern "C" fn(*mut f64)>,
    need: usize,
    _memory: Arc<Memory>,
}

/// Most instructions compiled into one function (register allocation grows faster than
/// linearly with a function's size).
pub const CHUNK: usize = 1000;

impl NativeFn {
    /// Runs the code over `s`.
    ///
    /// # Panics
    /// If `s` is shorter than the slots the code reads or writes.
    #[inline]
    pub fn run(&self, s: &mut [f64]) {
        assert!(s.len() >= self.need, "slot array too short for the code");
        let p = s.as_mut_ptr();
        for f in &self.fns {
            // SAFETY: the functions read and write only slots below `need` (offsets fixed at
            // compile time from the instructions themselves), `need <= s.len()`, and their
            // memory lives as long as `self`.
            unsafe { f(p) }
        }
    }
}

/// The slot count `code` needs (one past its largest slot).
pub fn need(code: &[Instr]) -> usize {
    let mut need = 0usize;
    for ins in code {
        ins.for_each_operand(&mut |s| need = need.max(s as usize + 1));
        need = need.max(ins.dst() as usize + 1);
    }
    need
}

/// Compiles every segment to a native function (None for an empty segment), all in one
/// module.
pub fn compile(segments: &[&[Instr]]) -> Result<Vec<Option<NativeFn>>, JitError> {
    let mut module = JITModule::new(JITBuilder::with_isa(isa()?, default_libcall_names()));
    let mut ctx = module.make_context();
    let mut fctx = FunctionBuilderContext::new();
    let ptr = module.target_config().pointer_type();
    let mut ids: Vec<Option<(Vec<FuncId>, usize)>> = Vec::with_capacity(segments.len());
    for code in segments {
        if code.is_empty() {
            ids.push(None);
            continue;
        }
        let need = need(code);
        if need > 1 << 28 {
            return Err(JitError::TooLarge(need));
        }
        let mut chunks = Vec::new();
        for chunk in code.chunks(CHUNK) {
            ctx.func.signature = module.make_signature();
            ctx.func.signature.params.push(AbiParam::new(ptr));
            let id = module.declare_anonymous_function(&ctx.func.signature).map_err(codegen)?;
            ctx.func.name = UserFuncName::user(0, id.as_u32());
            lower::build(&mut ctx.func, &mut fctx, chunk, need, module.target_config());
            module.define_function(id, &mut ctx).map_err(codegen)?;
            module.clear_context(&mut ctx);
            chunks.push(id);
        }
        ids.push(Some((chunks, need)));
    }
    module.finalize_definitions().map_err(codegen)?;
    let entry = |id: &FuncId| {
        let p = module.get_finalized_function(*id);
        // SAFETY: `p` is a finalized function of the module, built with the signature
        // `fn(ptr)` in the target's default (C) calling convention.
        unsafe { std::mem::transmute::<*const u8, unsafe extern "C" fn(*mut f64)>(p) }
    };
    let fns: Vec<_> = ids.iter().map(|x| x.as_ref().map(|(c, need)| (c.iter().map(entry).collect(), *need))).collect();
    let memory = Arc::new(Memory(Mutex::new(Some(module))));
    let native = |(fns, need)| NativeFn { fns, need, _memory: Arc::clone(&memory) };
    Ok(fns.into_iter().map(|a| a.map(native)).collect())
}

fn codegen(e: impl std::fmt::Display) -> JitError {
    JitError::Codegen(e.to_string())
}

/// Whether Cranelift can generate code for this machine.
pub fn host_supported() -> Result<(), JitError> {
    isa().map(|_| ())
}

/// The host's code generator. Without Cranelift's mid-end optimizer (`opt_level = none`):
/// the lowering already reads each slot once per window and computes nothing twice, and the
/// optimizer's value numbering merged the constants and call addresses into values that live
/// through a whole function, which made register allocation 3.5x slower on the Hopf CPG for
/// no faster code (BENCHMARKS.md).
fn isa() -> Result<cranelift_codegen::isa::OwnedTargetIsa, JitError> {
    let mut flags = settings::builder();
    let set = |f: &mut settings::Builder, k: &str, v: &str| f.set(k, v).map_err(|e| JitError::Target(e.to_string()));
    set(&mut flags, "opt_level", "none")?;
    set(&mut flags, "use_colocated_libcalls", "false")?;
    set(&mut flags, "is_pic", "false")?;
    set(&mut flags, "enable_verifier", "false")?;
    let builder = cranelift_native::builder().map_err(|e| JitError::Target(e.to_string()))?;
    builder.finish(settings::Flags::new(flags)).map_err(|e| JitError::Target(e.to_string()))
}
