//! `cargo xtask serve`: build the web app and serve it at http://127.0.0.1:8080.
//! `cargo xtask test`: every test (engine, CLI, snapshots), then the web bundle
//! and the browser test in headless Chromium.
//! `cargo xtask build-web`: only the bundle, into dist/.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

const WASM_BINDGEN_VERSION: &str = "0.2.130";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lives in the repo").to_path_buf()
}

fn usage() -> &'static str {
    "usage: cargo xtask <command>\n\n\
     commands:\n  \
     serve [--port N] [--no-build] [--no-wasm-opt]   build the web app and serve it on 127.0.0.1\n  \
     build-web [--no-wasm-opt]                        build the web bundle into dist/\n  \
     test                                             run every test, the browser test included\n"
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flag = |f: &str| args.iter().any(|a| a == f);
    let result = match args.first().map(String::as_str) {
        Some("serve") => {
            let port = args
                .iter()
                .position(|a| a == "--port")
                .and_then(|i| args.get(i + 1))
                .map(|p| p.parse::<u16>().map_err(|_| format!("--port {p}: not a port number")))
                .transpose();
            port.and_then(|port| {
                if !flag("--no-build") {
                    build_web(!flag("--no-wasm-opt"))?;
                }
                serve(&root().join("dist"), port.unwrap_or(8080))
            })
        }
        Some("build-web") => build_web(!flag("--no-wasm-opt")),
        Some("test") => test_all(),
        Some("-h" | "--help" | "help") | None => {
            print!("{}", usage());
            Ok(())
        }
        Some(other) => Err(format!("unknown command `{other}`\n\n{}", usage())),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cmd: &mut Command) -> Result<(), String> {
    let shown = format!("{cmd:?}");
    eprintln!("xtask: {shown}");
    let status = cmd.status().map_err(|e| format!("cannot run {shown}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{shown} failed ({status})"))
    }
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    c
}

fn is_root() -> bool {
    Command::new("id").arg("-u").output().map(|o| o.stdout.starts_with(b"0")).unwrap_or(false)
}

/// Adds the wasm32 target if rustup lacks it.
fn ensure_wasm_target() -> Result<(), String> {
    let out = Command::new("rustup").args(["target", "list", "--installed"]).output();
    match out {
        Ok(o) if String::from_utf8_lossy(&o.stdout).lines().any(|l| l.trim() == "wasm32-unknown-unknown") => Ok(()),
        Ok(_) => run(Command::new("rustup").args(["target", "add", "wasm32-unknown-unknown"])),
        Err(_) => Ok(()), // no rustup: the build below says what is missing
    }
}

/// The wasm-bindgen version in Cargo.lock must equal the one linked here.
fn check_bindgen_version() -> Result<(), String> {
    let lock = std::fs::read_to_string(root().join("Cargo.lock")).map_err(|e| format!("Cargo.lock: {e}"))?;
    let mut lines = lock.lines();
    while let Some(l) = lines.next() {
        if l == "name = \"wasm-bindgen\"" {
            let v = lines.next().unwrap_or("");
            let v = v.trim_start_matches("version = \"").trim_end_matches('"');
            if v != WASM_BINDGEN_VERSION {
                return Err(format!(
                    "Cargo.lock has wasm-bindgen {v}, xtask links wasm-bindgen-cli-support {WASM_BINDGEN_VERSION}: pin both to the same version"
                ));
            }
            return Ok(());
        }
    }
    Err("wasm-bindgen is not in Cargo.lock".into())
}

/// Cargo lets RUSTFLAGS replace, not extend, the target's rustflags in
/// .cargo/config.toml, which the bundle needs.
fn check_rustflags() -> Result<(), String> {
    for v in ["RUSTFLAGS", "CARGO_ENCODED_RUSTFLAGS"] {
        if std::env::var_os(v).is_some_and(|f| !f.is_empty()) {
            return Err(format!(
                "{v} is set, and cargo would build the wasm with it instead of the flags in .cargo/config.toml \
                 (simd128, getrandom's browser backend): unset it, or use CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUSTFLAGS with those flags added"
            ));
        }
    }
    Ok(())
}

fn build_web(optimise: bool) -> Result<(), String> {
    check_rustflags()?;
    ensure_wasm_target()?;
    check_bindgen_version()?;
    run(cargo().args(["build", "--profile", "web", "--lib", "--target", "wasm32-unknown-unknown"]))?;
    let target = std::env::var("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|_| root().join("target"));
    let wasm = target.join("wasm32-unknown-unknown/web/fingercal.wasm");
    let dist = root().join("dist");
    std::fs::create_dir_all(&dist).map_err(|e| format!("{}: {e}", dist.display()))?;
    eprintln!("xtask: wasm-bindgen {WASM_BINDGEN_VERSION} {}", wasm.display());
    let mut b = wasm_bindgen_cli_support::Bindgen::new();
    b.web(true)
        .map_err(|e| e.to_string())?
        .input_path(&wasm)
        .out_name("fingercal")
        .typescript(true)
        .debug(false)
        .demangle(true)
        .keep_debug(false)
        .remove_name_section(true)
        .remove_producers_section(true)
        .omit_default_module_path(false);
    b.generate(&dist).map_err(|e| format!("wasm-bindgen: {e}"))?;
    let bundle = dist.join("fingercal_bg.wasm");
    if optimise {
        wasm_opt(&bundle)?;
    }
    std::fs::copy(root().join("index.html"), dist.join("index.html")).map_err(|e| format!("index.html: {e}"))?;
    let copy_dir = |from: &Path, to: &Path| -> Result<(), String> {
        std::fs::create_dir_all(to).map_err(|e| e.to_string())?;
        for e in std::fs::read_dir(from).map_err(|e| format!("{}: {e}", from.display()))? {
            let e = e.map_err(|e| e.to_string())?;
            std::fs::copy(e.path(), to.join(e.file_name())).map_err(|e| e.to_string())?;
        }
        Ok(())
    };
    copy_dir(&root().join("web"), &dist)?;
    // The bundle carries modified fonts, and their licences ask that each copy
    // come with them.
    for f in ["UFL.txt", "Hack-LICENSE.txt"] {
        let from = root().join("assets/fonts").join(f);
        std::fs::copy(&from, dist.join(f)).map_err(|e| format!("{}: {e}", from.display()))?;
    }
    let bytes = std::fs::read(&bundle).map_err(|e| e.to_string())?;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    gz.write_all(&bytes).map_err(|e| e.to_string())?;
    let gz = gz.finish().map_err(|e| e.to_string())?;
    eprintln!(
        "xtask: dist/fingercal_bg.wasm {:.2} MB raw, {:.2} MB gzipped",
        bytes.len() as f64 / 1e6,
        gz.len() as f64 / 1e6
    );
    Ok(())
}

/// Shrinks the bundle with npm's binaryen (package.json; Debian's older
/// binaryen produces a broken module). Skipped, with a note, without npm.
fn wasm_opt(bundle: &Path) -> Result<(), String> {
    let wasm_opt = root().join("node_modules/.bin/wasm-opt");
    if !wasm_opt.exists() {
        if Command::new("npm").arg("--version").output().is_err() {
            eprintln!("xtask: npm not found, so no wasm-opt; the bundle is not size-optimised");
            return Ok(());
        }
        run(Command::new("npm").args(["ci", "--no-audit", "--no-fund"]).current_dir(root()))?;
    }
    let tmp = bundle.with_extension("opt.wasm");
    // The features rustc enables for wasm32 by default, and simd128 (see
    // .cargo/config.toml); `--all-features` would let binaryen emit proposals
    // that browsers reject.
    let features = [
        "--enable-bulk-memory",
        "--enable-nontrapping-float-to-int",
        "--enable-sign-ext",
        "--enable-mutable-globals",
        "--enable-reference-types",
        "--enable-multivalue",
        "--enable-simd",
    ];
    run(Command::new(&wasm_opt).arg("-Oz").args(features).arg(bundle).arg("-o").arg(&tmp))?;
    std::fs::rename(&tmp, bundle).map_err(|e| e.to_string())
}

fn mime(p: &Path) -> &'static str {
    match p.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("js" | "mjs") => "text/javascript",
        Some("wasm") => "application/wasm",
        Some("css") => "text/css",
        Some("png") => "image/png",
        Some("svg") => "image/svg+xml",
        Some("ico") => "image/x-icon",
        Some("json") => "application/json",
        Some("csv") => "text/csv",
        Some("txt") => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

fn serve(dir: &Path, port: u16) -> Result<(), String> {
    if !dir.join("index.html").exists() {
        return Err(format!("{} has no index.html: run `cargo xtask build-web` first", dir.display()));
    }
    let addr = format!("127.0.0.1:{port}");
    let server = tiny_http::Server::http(&addr).map_err(|e| format!("cannot listen on {addr}: {e}"))?;
    println!("fingercal is served at http://{addr}/ (Ctrl-C to stop)");
    for rq in server.incoming_requests() {
        let path = rq.url().split(['?', '#']).next().unwrap_or("/").to_string();
        let rel = if path == "/" { "index.html".to_string() } else { path.trim_start_matches('/').to_string() };
        let file = (!rel.split('/').any(|c| c == "..")).then(|| dir.join(&rel)).filter(|p| p.is_file());
        let response = match file.and_then(|p| std::fs::File::open(&p).ok().map(|f| (p, f))) {
            Some((p, f)) => tiny_http::Response::from_file(f)
                .with_header(
                    tiny_http::Header::from_bytes(&b"Content-Type"[..], mime(&p).as_bytes()).expect("valid header"),
                )
                .with_header(
                    tiny_http::Header::from_bytes(&b"Cache-Control"[..], &b"no-store"[..]).expect("valid header"),
                )
                .boxed(),
            None => tiny_http::Response::from_string("404 not found").with_status_code(404).boxed(),
        };
        let _ = rq.respond(response);
    }
    Ok(())
}

/// Installs what the tests need that a fresh Debian machine lacks (as root).
fn ensure_system_packages() -> Result<(), String> {
    let lavapipe = Path::new("/usr/share/vulkan/icd.d")
        .read_dir()
        .is_ok_and(|d| d.flatten().any(|e| e.file_name().to_string_lossy().starts_with("lvp_icd")));
    let mut missing = Vec::new();
    if !lavapipe {
        missing.push("mesa-vulkan-drivers");
    }
    if !Path::new("/usr/bin/chromium").exists() {
        missing.push("chromium");
    }
    if Command::new("node").arg("--version").output().is_err() {
        missing.extend(["nodejs", "npm"]);
    }
    if missing.is_empty() {
        return Ok(());
    }
    if !is_root() {
        return Err(format!(
            "missing system packages; install them with: sudo apt-get install -y {}",
            missing.join(" ")
        ));
    }
    run(Command::new("apt-get").arg("update"))?;
    run(Command::new("apt-get").args(["install", "-y"]).args(&missing).env("DEBIAN_FRONTEND", "noninteractive"))
}

fn test_all() -> Result<(), String> {
    // Before the native tests, not after them: the bundle comes last.
    check_rustflags()?;
    ensure_system_packages()?;
    ensure_wasm_target()?;
    // Engine alone first: it must build and pass without the GUI.
    run(cargo().args(["test", "--no-default-features", "--lib", "--tests"]))?;
    run(cargo().args(["test", "--all-targets"]).env("XDG_RUNTIME_DIR", std::env::temp_dir()))?;
    // The same optimised bundle that `serve` gives users.
    build_web(true)?;
    if !root().join("node_modules/playwright-core").exists() {
        run(Command::new("npm").args(["ci", "--no-audit", "--no-fund"]).current_dir(root()))?;
    }
    run(Command::new("node").args(["--test", "tests/browser/"]).current_dir(root()))
}
