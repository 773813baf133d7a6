//! `pulloff serve`: a folder of static files over HTTP, for the explorer (web/). GET and HEAD
//! only; a path is served only if it resolves (symbolic links followed) to a file inside the
//! folder; a folder's index.html stands for the folder and folders are never listed.
//!
//! HTTP/1.1 on the standard library, one thread a connection and one request a connection
//! (`Connection: close`), with timeouts: a client that sends nothing for 10 s, or reads nothing
//! of its answer for 30 s, is dropped, so stalled clients hold up only themselves and never
//! pile up. (tiny_http 0.12 was tried first: its accepting thread ends at its first error, a
//! connection could wait unserved while stalled ones held its reader threads, and it has no
//! timeouts.)

use std::fs::File;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Most connections served at once; beyond it a new one is closed at once.
const MAX_CONNECTIONS: usize = 512;
/// Longest wait for a request's head, and for a client to take more of its answer.
const READ_TIMEOUT: Duration = Duration::from_secs(10);
const WRITE_TIMEOUT: Duration = Duration::from_secs(30);
/// Longest request head (request line and headers).
const MAX_HEAD: usize = 16 << 10;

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
    // The absolute form (`GET http://host/path`), which HTTP/1.1 servers must accept.
    let url = match url.split_once("://") {
        Some((scheme, rest)) if scheme.eq_ignore_ascii_case("http") => {
            rest.find('/').map_or("/", |i| &rest[i..])
        }
        _ => url,
    };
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
    if real.is_file() && decoded.ends_with('/') {
        // `/index.html/`: no such folder (served as the page, its relative links would break).
        return None;
    }
    if real.is_dir() {
        real = real.join("index.html").canonicalize().ok()?;
    }
    (real.starts_with(root) && real.is_file()).then_some(real)
}

/// Writes a whole response: status, headers, and `body` (none for HEAD).
fn respond(
    stream: &mut TcpStream,
    status: &str,
    headers: &[(&str, &str)],
    length: u64,
    body: Option<&mut dyn Read>,
) -> std::io::Result<()> {
    let mut head =
        format!("HTTP/1.1 {status}\r\nContent-Length: {length}\r\nConnection: close\r\n");
    for (k, v) in headers {
        head.push_str(&format!("{k}: {v}\r\n"));
    }
    head.push_str("\r\n");
    stream.write_all(head.as_bytes())?;
    if let Some(body) = body {
        std::io::copy(body, stream)?;
    }
    stream.flush()
}

/// A plain-text answer (errors).
fn plain(stream: &mut TcpStream, status: &str, extra: &[(&str, &str)], head_only: bool) {
    let text = format!("{status}\n");
    let mut headers = vec![("Content-Type", "text/plain; charset=utf-8")];
    headers.extend_from_slice(extra);
    let mut body = text.as_bytes();
    let body: Option<&mut dyn Read> = if head_only { None } else { Some(&mut body) };
    let _ = respond(stream, status, &headers, text.len() as u64, body);
}

/// Reads one request's head; answers it.
fn connection(mut stream: TcpStream, root: &Path) {
    let _ = stream.set_read_timeout(Some(READ_TIMEOUT));
    let _ = stream.set_write_timeout(Some(WRITE_TIMEOUT));
    let Ok(reader) = stream.try_clone() else {
        return;
    };
    let mut reader = BufReader::new(reader.take(MAX_HEAD as u64));
    // The request line, then the headers to the blank line (none of them matters to a static
    // server). A head longer than MAX_HEAD is answered 431; one cut short (the client silent
    // for READ_TIMEOUT, or gone) is dropped.
    let mut whole =
        |buf: &mut Vec<u8>| reader.read_until(b'\n', buf).is_ok() && buf.ends_with(b"\n");
    let mut line = Vec::new();
    let mut complete = whole(&mut line);
    while complete {
        let mut h = Vec::new();
        complete = whole(&mut h);
        if h == b"\r\n" || h == b"\n" {
            break;
        }
    }
    if !complete {
        if reader.get_ref().limit() == 0 {
            plain(
                &mut stream,
                "431 Request Header Fields Too Large",
                &[],
                false,
            );
        }
        return;
    }
    let Ok(line) = std::str::from_utf8(&line) else {
        plain(&mut stream, "400 Bad Request", &[], false);
        return;
    };
    let mut parts = line.split_whitespace();
    let (Some(method), Some(target), Some(version)) = (parts.next(), parts.next(), parts.next())
    else {
        plain(&mut stream, "400 Bad Request", &[], false);
        return;
    };
    if !version.starts_with("HTTP/1.") {
        plain(&mut stream, "505 HTTP Version Not Supported", &[], false);
        return;
    }
    let head_only = method == "HEAD";
    if method != "GET" && !head_only {
        let allow = [("Allow", "GET, HEAD")];
        plain(&mut stream, "405 Method Not Allowed", &allow, false);
        return;
    }
    let found = resolve(root, target).and_then(|path| {
        let file = File::open(&path).ok()?;
        let length = file.metadata().ok()?.len();
        Some((path, file, length))
    });
    let Some((path, mut file, length)) = found else {
        plain(&mut stream, "404 Not Found", &[], head_only);
        return;
    };
    let headers = [
        ("Content-Type", mime(&path)),
        ("X-Content-Type-Options", "nosniff"),
        ("Cache-Control", "no-cache"),
    ];
    let body: Option<&mut dyn Read> = if head_only { None } else { Some(&mut file) };
    let _ = respond(&mut stream, "200 OK", &headers, length, body);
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
    // `[::1]` as well as `::1`.
    let bare = host.trim_start_matches('[').trim_end_matches(']');
    let listener = match TcpListener::bind((bare, port)) {
        Ok(l) => l,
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
    // Every interface (0.0.0.0, ::) is not an address a browser opens: this machine's loopback
    // is, and the others are reached by the machine's own addresses.
    let url = match listener.local_addr() {
        Ok(a) if a.ip().is_unspecified() && a.is_ipv6() => {
            format!("http://[::1]:{}/ (every interface)", a.port())
        }
        Ok(a) if a.ip().is_unspecified() => {
            format!("http://127.0.0.1:{}/ (every interface)", a.port())
        }
        Ok(a) if a.is_ipv6() => format!("http://[{}]:{}/", a.ip(), a.port()),
        Ok(a) => format!("http://{}:{}/", a.ip(), a.port()),
        Err(_) => format!("http://{host}:{port}/"),
    };
    println!("serving {} at {url} (Ctrl-C stops)", root.display());
    let _ = std::io::stdout().flush();
    let root = Arc::new(root);
    let open = Arc::new(AtomicUsize::new(0));
    let mut warned = false;
    for stream in listener.incoming() {
        let stream = match stream {
            Ok(s) => s,
            Err(e) => {
                // Out of descriptors, say: wait for connections to close and go on.
                if !warned {
                    eprintln!("warning: serve: a connection could not be accepted: {e}");
                    warned = true;
                }
                std::thread::sleep(Duration::from_millis(50));
                continue;
            }
        };
        if open.fetch_add(1, Ordering::SeqCst) >= MAX_CONNECTIONS {
            open.fetch_sub(1, Ordering::SeqCst);
            continue; // closed at once
        }
        let (root, done) = (Arc::clone(&root), Arc::clone(&open));
        let spawned = std::thread::Builder::new().spawn(move || {
            connection(stream, &root);
            done.fetch_sub(1, Ordering::SeqCst);
        });
        if spawned.is_err() {
            open.fetch_sub(1, Ordering::SeqCst);
        }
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
        let absolute = resolve(&root, "http://x/sub/a%20b.js");
        assert_eq!(absolute, Some(root.join("sub/a b.js")));
        assert_eq!(
            resolve(&root, "HTTP://x:8080"),
            Some(root.join("index.html"))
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
            "/index.html/",
            "http://x/../secret.txt",
        ] {
            assert_eq!(resolve(&root, bad), None, "{bad}");
        }
        assert_eq!(mime(Path::new("x.wasm")), "application/wasm");
        assert_eq!(mime(Path::new("x.JS")), "text/javascript; charset=utf-8");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
