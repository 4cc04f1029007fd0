//! Builds the viewer page (web/: TypeScript, three.js, Vite) into OUT_DIR/web, which the crate
//! embeds. Needs Node.js 20+ with npm; without them (or with RADIOSITY_SKIP_WEB_BUILD set) it
//! embeds a page that says how to build the viewer, and warns.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let manifest = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let web = manifest.join("..").join("..").join("web");
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("web");
    for f in [
        "src",
        "index.html",
        "package.json",
        "package-lock.json",
        "vite.config.ts",
        "tsconfig.json",
    ] {
        println!("cargo:rerun-if-changed={}", web.join(f).display());
    }
    println!("cargo:rerun-if-env-changed=RADIOSITY_SKIP_WEB_BUILD");
    std::fs::create_dir_all(&out).expect("OUT_DIR is writable");
    let reason = if env::var_os("RADIOSITY_SKIP_WEB_BUILD").is_some() {
        Some("RADIOSITY_SKIP_WEB_BUILD is set".to_string())
    } else if !web.join("package.json").exists() {
        Some(format!("{} has no package.json", web.display()))
    } else {
        build(&web, &out).err()
    };
    if let Some(reason) = reason {
        println!("cargo:warning=the viewer page was not built ({reason}); `radiosity serve` will show how to build it");
        placeholder(&out, &reason);
    }
}

fn npm() -> Command {
    Command::new(if cfg!(windows) { "npm.cmd" } else { "npm" })
}

fn run(mut cmd: Command, what: &str) -> Result<(), String> {
    let output = cmd
        .output()
        .map_err(|e| format!("could not run npm ({e}): install Node.js 20 or newer"))?;
    if output.status.success() {
        return Ok(());
    }
    let tail = |b: &[u8]| {
        let s = String::from_utf8_lossy(b);
        s.lines()
            .rev()
            .take(15)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join("\n")
    };
    Err(format!(
        "{what} failed ({}):\n{}\n{}",
        output.status,
        tail(&output.stdout),
        tail(&output.stderr)
    ))
}

fn modified(p: &Path) -> Option<std::time::SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

fn build(web: &Path, out: &Path) -> Result<(), String> {
    // npm ci only when the installed packages are older than the lock file
    let installed = modified(&web.join("node_modules").join(".package-lock.json"));
    let locked = modified(&web.join("package-lock.json"));
    if installed.is_none() || installed < locked {
        let mut cmd = npm();
        cmd.current_dir(web)
            .args(["ci", "--no-audit", "--no-fund", "--loglevel=error"]);
        run(cmd, "npm ci")?;
    }
    let mut cmd = npm();
    cmd.current_dir(web)
        .args(["run", "build", "--", "--outDir"])
        .arg(out)
        .arg("--emptyOutDir");
    run(cmd, "npm run build")?;
    if !out.join("index.html").exists() {
        return Err("npm run build wrote no index.html".into());
    }
    Ok(())
}

fn placeholder(out: &Path, reason: &str) {
    let escaped = reason.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
    let html = format!(
        "<!doctype html><meta charset=utf-8><title>radiosity viewer not built</title>\
         <body style=\"font-family:sans-serif;max-width:46em;margin:3em auto\">\
         <h1>The viewer page was not built</h1><p>This binary was compiled without the page \
         (<code>web/</code>). Install Node.js 20 or newer with npm and rebuild \
         (<code>cargo build --release -p radiosity-cli</code>); the build runs \
         <code>npm ci</code> and <code>npm run build</code> in <code>web/</code>.</p>\
         <p>The server's API works without it (docs/viewer.md).</p><pre>{escaped}</pre>"
    );
    std::fs::write(out.join("index.html"), html).expect("OUT_DIR is writable");
    std::fs::write(out.join("PLACEHOLDER"), reason).expect("OUT_DIR is writable");
}
