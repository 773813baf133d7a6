//! `pulloff serve`: a folder of static files over HTTP, for the explorer (web/). GET and HEAD
//! only; a path is served only if it resolves (symbolic links followed) to a file inside the
//! folder; a folder's index.html stands for the folder and folders are never listed. A few
//! threads answer requests side by side (tiny_http, blocking; no async runtime).

use std::fs::File;
use std::path::{Component, Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use tiny_http::{Header, Method, Request, Response, Server};

/// Threads answering requests.
const WORKERS: usize = 4;

/// The Content-Type of a file by its extension (what a browser needs to run the page: `.wasm`
/// must be application/wasm for streaming compilation, `.js` a JavaScript type for modules).
pub(crate) fn mime(path: &Path) -> &'static str {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("html" | "htm") => "text/html; charset=utf-8",
        Some("js" | "mjs") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("wasm") => "application/wasm",
        Some("json") => "application/json",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        Some("jpg" | "jpeg") => "image/jpeg",
        Some("ico") => "image/x-icon",
        Some("csv") => "text/csv; charset=utf-8",
        Some("txt" | "md") | None => "text/plain; charset=utf-8",
        Some(_) => "application/octet-stream",
    }
}

/// `%XX` sequences decoded; `None` if one is malformed or the result is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The file under `root` (canonical) that the request target `url` names, or `None` (not
/// found, or not allowed: `..`, a NUL, a backslash, a link leading out of `root`, a folder
/// without index.html).
pub(crate) fn resolve(root: &Path, url: &str) -> Option<PathBuf> {
    let path = url.split(['?', '#']).next().unwrap_or("");
    let decoded = percent_decode(path)?;
    if !decoded.starts_with('/') || decoded.contains(['\0', '\\']) {
        return None;
    }
    let mut full = root.to_path_buf();
    for part in Path::new(&decoded).components() {
        match part {
            Component::RootDir | Component::CurDir => {}
            Component::Normal(p) => full.push(p),
            Component::ParentDir | Component::Prefix(_) => return None,
        }
    }
    let mut real = full.canonicalize().ok()?;
    if real.is_dir() {
        real = real.join("index.html").canonicalize().ok()?;
    }
    (real.starts_with(root) && real.is_file()).then_some(real)
}

/// `response` with the header `name: value` (ASCII constants of this file, or a MIME type from
/// [`mime`]; one that is not valid would be left out).
fn with<R: std::io::Read>(mut response: Response<R>, name: &str, value: &str) -> Response<R> {
    if let Ok(h) = Header::from_bytes(name.as_bytes(), value.as_bytes()) {
        response.add_header(h);
    }
    response
}

fn answer(root: &Path, request: Request) {
    let method = request.method().clone();
    let plain = |code: u16, text: &str| {
        let r = Response::from_string(text).with_status_code(code);
        with(r, "Content-Type", "text/plain; charset=utf-8")
    };
    if !matches!(method, Method::Get | Method::Head) {
        let r = plain(405, "405 method not allowed: GET or HEAD\n");
        let _ = request.respond(with(r, "Allow", "GET, HEAD"));
        return;
    }
    let Some(path) = resolve(root, request.url()) else {
        let _ = request.respond(plain(404, "404 not found\n"));
        return;
    };
    let file = match File::open(&path) {
        Ok(f) => f,
        Err(_) => {
            let _ = request.respond(plain(404, "404 not found\n"));
            return;
        }
    };
    let r = with(Response::from_file(file), "Content-Type", mime(&path));
    let r = with(r, "X-Content-Type-Options", "nosniff");
    let _ = request.respond(with(r, "Cache-Control", "no-cache"));
}

/// Serves `dir` on `host:port` until the process is stopped; exit code 2 for a folder that is
/// not one, 1 when the address cannot be listened on (taken, or not this machine's).
pub(crate) fn serve(dir: &Path, host: &str, port: u16) -> ExitCode {
    let root = match dir.canonicalize() {
        Ok(r) if r.is_dir() => r,
        _ => {
            eprintln!(
                "error: serve: {} is not a folder{}",
                dir.display(),
                if dir == Path::new("web/dist") {
                    " (build the explorer first: bash web/build.sh)"
                } else {
                    ""
                }
            );
            return ExitCode::from(2);
        }
    };
    let server = match Server::http((host, port)) {
        Ok(s) => Arc::new(s),
        Err(e) => {
            eprintln!(
                "error: serve: cannot listen on {host}:{port}: {e}{}",
                if port != 0 {
                    " (is another server on that port? choose another with --port, or --port 0 for any free one)"
                } else {
                    ""
                }
            );
            return ExitCode::from(1);
        }
    };
    let url = match server.server_addr().to_ip() {
        Some(a) if a.is_ipv6() => format!("http://[{}]:{}/", a.ip(), a.port()),
        Some(a) => format!("http://{}:{}/", a.ip(), a.port()),
        None => format!("http://{host}:{port}/"),
    };
    println!("serving {} at {url} (Ctrl-C stops)", root.display());
    let workers: Vec<_> = (0..WORKERS)
        .map(|_| {
            let (server, root) = (Arc::clone(&server), root.clone());
            std::thread::spawn(move || {
                while let Ok(request) = server.recv() {
                    answer(&root, request);
                }
            })
        })
        .collect();
    for w in workers {
        let _ = w.join();
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_resolve_inside_the_root_only() {
        let dir = std::env::temp_dir().join(format!("pulloff-serve-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("site/sub")).unwrap();
        std::fs::write(dir.join("site/index.html"), "i").unwrap();
        std::fs::write(dir.join("site/sub/a b.js"), "a").unwrap();
        std::fs::write(dir.join("secret.txt"), "s").unwrap();
        std::os::unix::fs::symlink(dir.join("secret.txt"), dir.join("site/link.txt")).unwrap();
        let root = dir.join("site").canonicalize().unwrap();
        assert_eq!(resolve(&root, "/"), Some(root.join("index.html")));
        assert_eq!(
            resolve(&root, "/sub/a%20b.js?x=1"),
            Some(root.join("sub/a b.js"))
        );
        for bad in [
            "/../secret.txt",
            "/sub/../../secret.txt",
            "/%2e%2e/secret.txt",
            "/link.txt",
            "/sub/",
            "/nothing",
            "relative",
            "/a%zz",
            "/a%00b",
            "/..\\secret.txt",
        ] {
            assert_eq!(resolve(&root, bad), None, "{bad}");
        }
        assert_eq!(mime(Path::new("x.wasm")), "application/wasm");
        assert_eq!(mime(Path::new("x.JS")), "text/javascript; charset=utf-8");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
