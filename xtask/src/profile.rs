//! `cargo xtask profile [--top N] [--lines [--only TEXT]] [bin]`: where a firmware binary's
//! retired instructions go, per function (and with `--lines` per source line, inlined code at
//! its own line; `--only`: in functions whose name holds TEXT), under QEMU (the `bench_frame`
//! hub loop by default).
//!
//! QEMU logs every translation block it translates (`-d in_asm`: its instructions, one per line)
//! and every block it executes (`-d exec,nochain`: its address and the symbol it lies in; `nochain`
//! so that chained blocks are logged too). A block's size times its executions, summed per
//! symbol, is that function's share of the run, inlined callees included. Nothing is sampled:
//! the figures are exact and the same on every run. The log is read from QEMU's stderr as it
//! comes (a run of `bench_frame` logs some 9 GB); the program's own output goes to stdout.

use std::collections::HashMap;
use std::io::{BufRead, BufReader};
use std::process::{ExitCode, Stdio};

use crate::bench::counted_qemu;
use crate::images::{llvm_tool, root, THUMB};
use crate::process::cargo;
use crate::setup::{ensure_qemu, ensure_toolchain};

pub fn profile(args: &[String]) -> ExitCode {
    let mut top = 40usize;
    let mut lines = false;
    let mut only = String::new();
    let mut bin = "bench_frame".to_string();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--top" => match it.next().and_then(|n| n.parse().ok()) {
                Some(n) => top = n,
                None => {
                    eprintln!("xtask profile: --top takes a number");
                    return ExitCode::from(2);
                }
            },
            "--lines" => lines = true,
            "--only" => match it.next() {
                Some(t) => only = t.clone(),
                None => {
                    eprintln!("xtask profile: --only takes a text");
                    return ExitCode::from(2);
                }
            },
            other if !other.starts_with('-') => bin = other.to_string(),
            other => {
                eprintln!("xtask profile: unknown option {other}; use [--top N] [--lines [--only TEXT]] [bin]");
                return ExitCode::from(2);
            }
        }
    }
    if let Err(e) = ensure_toolchain().and_then(|()| ensure_qemu()) {
        eprintln!("xtask profile: {e}");
        return ExitCode::FAILURE;
    }
    let root = root();
    let built = cargo()
        .current_dir(root.join("firmware"))
        .args(["build", "--release", "--bin", &bin])
        .status();
    if !matches!(built, Ok(s) if s.success()) {
        eprintln!("xtask profile: building {bin} failed");
        return ExitCode::FAILURE;
    }
    // The log on stderr, the program's own output (semihosting) on stdout as it is.
    let mut child = match counted_qemu(&root, &bin)
        .args(["-d", "exec,nochain,in_asm", "-D", "/dev/stderr"])
        .stderr(Stdio::piped())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => {
            eprintln!("xtask profile: cannot start qemu-system-arm: {e}");
            return ExitCode::FAILURE;
        }
    };
    let Some(out) = child.stderr.take() else {
        eprintln!("xtask profile: no output from QEMU");
        return ExitCode::FAILURE;
    };
    let profile = match read_log(BufReader::with_capacity(1 << 20, out), lines) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("xtask profile: reading QEMU's log: {e}");
            let _ = child.kill();
            return ExitCode::FAILURE;
        }
    };
    let status = child.wait();
    if !matches!(status, Ok(s) if s.success()) {
        eprintln!("xtask profile: {bin} did not exit cleanly under QEMU ({status:?})");
        return ExitCode::FAILURE;
    }
    print!("{}", profile.report(top));
    if lines {
        let elf = root
            .join("firmware/target")
            .join(THUMB)
            .join("release")
            .join(&bin);
        match source_lines(&elf) {
            Ok(map) => print!("{}", profile.line_report(&map, &only, top)),
            Err(e) => {
                eprintln!("xtask profile: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}

/// Instruction address → (source line, function), from `llvm-objdump -d -l`: the line table's
/// innermost location, so inlined code counts at its own line.
fn source_lines(elf: &std::path::Path) -> Result<HashMap<u32, (String, String)>, String> {
    let tool = llvm_tool("llvm-objdump")?;
    let out = std::process::Command::new(&tool)
        .args(["-d", "-l", "--no-show-raw-insn"])
        .arg(elf)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", tool.display()))?;
    if !out.status.success() {
        return Err(format!("{} failed on {}", tool.display(), elf.display()));
    }
    Ok(parse_objdump_lines(&String::from_utf8_lossy(&out.stdout)))
}

/// See [`source_lines`].
pub fn parse_objdump_lines(text: &str) -> HashMap<u32, (String, String)> {
    let mut map = HashMap::new();
    let (mut function, mut location) = (String::new(), String::from("?"));
    for l in text.lines() {
        let t = l.trim();
        if let Some(rest) = t.strip_prefix("; ") {
            if rest.contains(".rs:") {
                // "; /path/to/src/file.rs:123": the path from its last `src/`.
                location = match rest.rfind("/src/") {
                    Some(i) => rest[rest[..i].rfind('/').map_or(0, |j| j + 1)..].to_string(),
                    None => rest.to_string(),
                };
            }
        } else if let Some((addr, sym)) = t.split_once(" <") {
            // "00014d6a <symbol>:" starts a function.
            if let (Ok(_), Some(sym)) = (u32::from_str_radix(addr, 16), sym.strip_suffix(">:")) {
                function = demangle(sym);
                location = String::from("?");
            }
        } else if let Some((addr, _)) = t.split_once(':') {
            if let Ok(a) = u32::from_str_radix(addr, 16) {
                map.insert(a, (location.clone(), function.clone()));
            }
        }
    }
    map
}

/// Retired instructions per function over a run.
#[derive(Debug, Default)]
pub struct Profile {
    /// Symbol → instructions.
    pub per_symbol: HashMap<String, u64>,
    pub total: u64,
    /// Executed blocks whose size was never logged (should be none).
    pub unknown_blocks: u64,
    /// Other lines: QEMU's notes (blocks rewound for I/O, chains stopped) and messages.
    pub other_lines: u64,
    /// Instruction address → times executed (with `--lines` only).
    pub per_address: HashMap<u32, u64>,
}

impl Profile {
    /// The `top` functions, most instructions first, with their shares.
    pub fn report(&self, top: usize) -> String {
        let mut rows: Vec<(&String, &u64)> = self.per_symbol.iter().collect();
        rows.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
        let mut s = format!(
            "profile total={} functions={} unknown_blocks={}\n",
            self.total,
            rows.len(),
            self.unknown_blocks
        );
        for (name, n) in rows.into_iter().take(top) {
            let share = 100.0 * *n as f64 / self.total.max(1) as f64;
            s += &format!("{n:>13} {share:6.2}%  {}\n", demangle(name));
        }
        s
    }

    /// The `top` source lines, most instructions first, from per-address counts and `lines`
    /// (address → line and function), in the functions whose name contains `only`.
    pub fn line_report(
        &self,
        lines: &HashMap<u32, (String, String)>,
        only: &str,
        top: usize,
    ) -> String {
        let mut per_line: HashMap<(&str, &str), u64> = HashMap::new();
        for (a, n) in &self.per_address {
            let (l, f) = lines
                .get(a)
                .map_or(("?", "?"), |(l, f)| (l.as_str(), f.as_str()));
            if f.contains(only) {
                *per_line.entry((l, f)).or_default() += n;
            }
        }
        let mut rows: Vec<_> = per_line.into_iter().collect();
        rows.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        let mut s = format!("profile lines={}\n", rows.len());
        for ((line, function), n) in rows.into_iter().take(top) {
            let share = 100.0 * n as f64 / self.total.max(1) as f64;
            s += &format!("{n:>13} {share:6.2}%  {line}  [{function}]\n");
        }
        s
    }
}

/// Reads a QEMU `-d exec,nochain,in_asm` log (with the program's output mixed in).
/// With `per_address`, each instruction's count too.
pub fn read_log(mut input: impl BufRead, per_address: bool) -> std::io::Result<Profile> {
    let mut p = Profile::default();
    // Block start address → instructions in it (the latest translation of that address).
    let mut sizes: HashMap<u32, u64> = HashMap::new();
    // Block start address → its instructions' addresses (with `per_address`).
    let mut blocks: HashMap<u32, Vec<u32>> = HashMap::new();
    let mut block: Vec<u32> = Vec::new();
    // The block being listed: its first address and size so far.
    let mut listing: Option<(Option<u32>, u64)> = None;
    let mut line = String::new();
    loop {
        line.clear();
        if input.read_line(&mut line)? == 0 {
            break;
        }
        let l = line.trim_end();
        if let Some(rest) = l.strip_prefix("0x") {
            if let Some((first, n)) = listing.as_mut() {
                let addr = rest.get(..8).and_then(|h| u32::from_str_radix(h, 16).ok());
                if first.is_none() {
                    *first = addr;
                }
                *n += 1;
                if let (true, Some(a)) = (per_address, addr) {
                    block.push(a);
                }
            }
        } else if l.starts_with("IN:") {
            listing = Some((None, 0));
            block.clear();
        } else if let Some(rest) = l.strip_prefix("Trace ") {
            if let Some((Some(first), n)) = listing.take() {
                sizes.insert(first, n);
                if per_address {
                    blocks.insert(first, std::mem::take(&mut block));
                }
            }
            // "Trace 0: 0x7f..  [00800408/00000400/00000110/ff020200] symbol"
            let Some(open) = rest.find('[') else { continue };
            let fields = &rest[open + 1..];
            let pc = fields
                .split('/')
                .nth(1)
                .and_then(|h| u32::from_str_radix(h, 16).ok());
            let symbol = fields.find("] ").map_or("?", |i| fields[i + 2..].trim());
            match pc.and_then(|pc| sizes.get(&pc)) {
                Some(&n) => {
                    p.total += n;
                    *p.per_symbol.entry(symbol.to_string()).or_default() += n;
                    if let Some(addrs) = pc.and_then(|pc| blocks.get(&pc)) {
                        for a in addrs {
                            *p.per_address.entry(*a).or_default() += 1;
                        }
                    }
                }
                None => p.unknown_blocks += 1,
            }
        } else if l.starts_with("----") || l.is_empty() {
            if let Some((Some(first), n)) = listing.take() {
                sizes.insert(first, n);
                if per_address {
                    blocks.insert(first, std::mem::take(&mut block));
                }
            }
        } else if listing.is_none() {
            p.other_lines += 1;
        }
    }
    Ok(p)
}

/// A legacy-mangled Rust symbol (`_ZN…17h<hash>E`) as a path; anything else as it is.
pub fn demangle(sym: &str) -> String {
    let Some(mut rest) = sym.strip_prefix("_ZN") else {
        return sym.to_string();
    };
    let mut parts = Vec::new();
    while let Some(len_end) = rest.find(|c: char| !c.is_ascii_digit()) {
        let Ok(len) = rest[..len_end].parse::<usize>() else {
            break;
        };
        let Some(part) = rest.get(len_end..len_end + len) else {
            return sym.to_string();
        };
        parts.push(part);
        rest = &rest[len_end + len..];
    }
    if parts
        .last()
        .is_some_and(|h| h.len() == 17 && h.starts_with('h'))
    {
        parts.pop();
    }
    let mut s = parts.join("::");
    for (from, to) in [
        ("$LT$", "<"),
        ("$GT$", ">"),
        ("$RF$", "&"),
        ("$BP$", "*"),
        ("$C$", ","),
        ("$u20$", " "),
        ("$u27$", "'"),
        ("$u5b$", "["),
        ("$u5d$", "]"),
        ("$u7b$", "{"),
        ("$u7d$", "}"),
        ("$u3b$", ";"),
        ("..", "::"),
    ] {
        s = s.replace(from, to);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_count_their_instructions_at_every_execution() {
        let log = "\
----------------
IN: main
0x00000400:  f009 fb68  bl       #0x9ad4

Trace 0: 0x7f7960000100 [00800408/00000400/00000110/ff020200] main
----------------
IN: helper
0x00009ad4:  b580       push     {r7, lr}
0x00009ad6:  466f       mov      r7, sp
0x00009ad8:  bd80       pop      {r7, pc}

Trace 0: 0x7f7960000240 [00800408/00009ad4/00000110/ff020200] helper
cpu_io_recompile: rewound execution of TB to 00000428
Trace 0: 0x7f7960000240 [00800408/00009ad4/00000110/ff020200] helper
Trace 0: 0x7f7960000300 [00800408/00005000/00000110/ff020200] nowhere
";
        let p = read_log(log.as_bytes(), true).expect("reads");
        assert_eq!(p.per_symbol.get("main"), Some(&1));
        assert_eq!(p.per_symbol.get("helper"), Some(&6));
        assert_eq!(p.total, 7);
        assert_eq!(p.unknown_blocks, 1);
        assert_eq!(p.other_lines, 1);
        assert!(p.report(1).contains("helper"));
        assert!(!p.report(1).contains("main"));
        // Each of helper's instructions ran twice.
        assert_eq!(p.per_address.get(&0x9ad6), Some(&2));
        assert_eq!(p.per_address.get(&0x0400), Some(&1));
        let lines = parse_objdump_lines(
            "\
00009ad4 <helper>:
; /work/main/shared/src/fusion.rs:12
    9ad4:      \tpush\t{r7, lr}
; /work/main/shared/src/math.rs:40
    9ad6:      \tmov\tr7, sp
    9ad8:      \tpop\t{r7, pc}
",
        );
        assert_eq!(
            lines.get(&0x9ad4),
            Some(&("shared/src/fusion.rs:12".into(), "helper".into()))
        );
        assert_eq!(
            lines.get(&0x9ad8).map(|l| l.0.as_str()),
            Some("shared/src/math.rs:40")
        );
        let r = p.line_report(&lines, "", 5);
        assert!(!p.line_report(&lines, "main", 5).contains("helper"));
        assert!(r.contains("shared/src/math.rs:40  [helper]"), "{r}");
        assert!(
            r.lines()
                .nth(1)
                .is_some_and(|l| l.trim_start().starts_with('4')),
            "{r}"
        );
    }

    #[test]
    fn legacy_symbols_demangle_to_paths() {
        assert_eq!(
            demangle("_ZN11stride_core8pipeline8Pipeline6ingest17h40b902299c46b737E"),
            "stride_core::pipeline::Pipeline::ingest"
        );
        assert_eq!(
            demangle("_ZN15stride_firmware7sampler16Sampler$LT$S$GT$4tick17h76cca6796e6e7248E"),
            "stride_firmware::sampler::Sampler<S>::tick"
        );
        assert_eq!(demangle("__aeabi_memcpy4"), "__aeabi_memcpy4");
    }
}
