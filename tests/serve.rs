//! `pulloff serve` over real sockets: MIME types, nothing outside the folder (raw `..`, encoded
//! `..`, a symbolic link out), no listing, methods, concurrent requests, a taken port, a missing
//! folder.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

struct Served {
    child: Child,
    port: u16,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn serve(dir: &Path, port: u16) -> Served {
    serve_on(dir, port, "127.0.0.1").0
}

/// `pulloff serve` on `host`, and the line it printed.
fn serve_on(dir: &Path, port: u16, host: &str) -> (Served, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pulloff"))
        .args([
            "serve",
            dir.to_str().unwrap(),
            "--port",
            &port.to_string(),
            "--host",
            host,
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    // "serving DIR at http://127.0.0.1:PORT/ (Ctrl-C stops)"
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap();
    let port = url
        .trim_end_matches('/')
        .rsplit(':')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    (Served { child, port }, line)
}

/// (status, headers lower-cased, body) of one raw request line, sent as written (no client
/// normalises its path).
fn get(port: u16, method: &str, target: &str) -> (u16, String, Vec<u8>) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    // A server that stops answering fails the test instead of hanging it.
    s.set_read_timeout(Some(std::time::Duration::from_secs(30)))
        .unwrap();
    write!(
        s,
        "{method} {target} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).unwrap();
    let split = raw.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
    let head = String::from_utf8_lossy(&raw[..split]).to_ascii_lowercase();
    let status = head.split_whitespace().nth(1).unwrap().parse().unwrap();
    (status, head, raw[split + 4..].to_vec())
}

fn site(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pulloff-serve-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("site/pkg")).unwrap();
    std::fs::create_dir_all(dir.join("site/empty")).unwrap();
    std::fs::write(dir.join("site/index.html"), "<!doctype html>hello").unwrap();
    std::fs::write(dir.join("site/pkg/engine.wasm"), b"\0asm\x01\0\0\0").unwrap();
    std::fs::write(dir.join("site/pkg/glue.js"), "export {}").unwrap();
    std::fs::write(dir.join("site/style.css"), "body{}").unwrap();
    std::fs::write(dir.join("secret.txt"), "not yours").unwrap();
    std::os::unix::fs::symlink(dir.join("secret.txt"), dir.join("site/link.txt")).unwrap();
    std::os::unix::fs::symlink(dir.join("site/style.css"), dir.join("site/inside.css")).unwrap();
    dir
}

#[test]
fn serves_the_folder_with_its_types_and_nothing_outside_it() {
    let dir = site("types");
    let s = serve(&dir.join("site"), 0);
    let (status, head, body) = get(s.port, "GET", "/");
    assert_eq!(
        (status, body.as_slice()),
        (200, &b"<!doctype html>hello"[..])
    );
    assert!(
        head.contains("content-type: text/html; charset=utf-8"),
        "{head}"
    );
    for (path, mime) in [
        ("/pkg/engine.wasm", "application/wasm"),
        ("/pkg/glue.js", "text/javascript; charset=utf-8"),
        ("/style.css?v=2", "text/css; charset=utf-8"),
        ("/inside.css", "text/css; charset=utf-8"),
    ] {
        let (status, head, _) = get(s.port, "GET", path);
        assert_eq!(status, 200, "{path}");
        assert!(
            head.contains(&format!("content-type: {mime}")),
            "{path}: {head}"
        );
    }
    let (status, _, body) = get(s.port, "GET", "/pkg/engine.wasm");
    assert_eq!((status, body.as_slice()), (200, &b"\0asm\x01\0\0\0"[..]));
    // HEAD: the headers, no body.
    let (status, head, body) = get(s.port, "HEAD", "/pkg/glue.js");
    assert_eq!(status, 200);
    assert!(head.contains("application") || head.contains("javascript"));
    assert!(body.is_empty());
    for bad in [
        "/../secret.txt",
        "/pkg/../../secret.txt",
        "/%2e%2e/secret.txt",
        "/%2E%2E%2Fsecret.txt",
        "/link.txt",
        "/pkg/",
        "/empty",
        "/missing.html",
        "/%zz",
        "//etc/passwd",
        "/etc/passwd",
    ] {
        let (status, _, body) = get(s.port, "GET", bad);
        assert_eq!(status, 404, "{bad}");
        assert!(
            !String::from_utf8_lossy(&body).contains("not yours"),
            "{bad}"
        );
    }
    // Absolute paths: the file's own path on disk, and the absolute request form with `..`,
    // are read inside the folder (where there is no such file: 404) or refused (400); never
    // the file itself.
    let secret = dir.join("secret.txt");
    for bad in [
        secret.to_str().unwrap().to_string(),
        format!("http://x{}", secret.to_str().unwrap()),
        "http://x/../secret.txt".to_string(),
        "http://x/%2e%2e/secret.txt".to_string(),
    ] {
        let (status, _, body) = get(s.port, "GET", &bad);
        assert!(status == 404 || status == 400, "{bad}: {status}");
        assert!(
            !String::from_utf8_lossy(&body).contains("not yours"),
            "{bad}"
        );
    }
    let (status, head, _) = get(s.port, "POST", "/");
    assert_eq!(status, 405);
    assert!(head.contains("allow: get, head"), "{head}");
    // Side by side: 16 clients at once, each gets its own whole answer.
    let port = s.port;
    let threads: Vec<_> = (0..16)
        .map(|i| {
            std::thread::spawn(move || {
                let path = if i % 2 == 0 { "/" } else { "/pkg/glue.js" };
                get(port, "GET", path)
            })
        })
        .collect();
    for (i, t) in threads.into_iter().enumerate() {
        let (status, _, body) = t.join().unwrap();
        let want: &[u8] = if i % 2 == 0 {
            b"<!doctype html>hello"
        } else {
            b"export {}"
        };
        assert_eq!((status, body.as_slice()), (200, want));
    }
    drop(s);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// On every interface the URL printed is one a browser here opens (loopback), and says so.
#[test]
fn every_interface_prints_a_url_that_opens() {
    let dir = site("any");
    let (s, line) = serve_on(&dir.join("site"), 0, "0.0.0.0");
    assert!(
        line.contains(&format!("http://127.0.0.1:{}/ (every interface)", s.port)),
        "{line}"
    );
    let (status, _, body) = get(s.port, "GET", "/");
    assert_eq!(
        (status, body.as_slice()),
        (200, &b"<!doctype html>hello"[..])
    );
    drop(s);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_taken_port_and_a_missing_folder_are_clear_errors() {
    let dir = site("taken").join("site");
    let first = serve(&dir, 0);
    let out = Command::new(env!("CARGO_BIN_EXE_pulloff"))
        .args([
            "serve",
            dir.to_str().unwrap(),
            "--port",
            &first.port.to_string(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("cannot listen on 127.0.0.1:{}", first.port))
            && err.contains("--port"),
        "{err}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_pulloff"))
        .args(["serve", "/nonexistent/pulloff-dist"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "error: serve: /nonexistent/pulloff-dist is not a folder\n"
    );
}

#[test]
fn a_client_that_does_not_read_holds_up_only_itself() {
    let dir = site("stall");
    // Larger than any socket buffer: its answers block until read.
    std::fs::write(dir.join("site/big.bin"), vec![7u8; 8 << 20]).unwrap();
    let s = serve(&dir.join("site"), 0);
    let mut stalled = Vec::new();
    for _ in 0..6 {
        let mut c = TcpStream::connect(("127.0.0.1", s.port)).unwrap();
        let one = "GET /big.bin HTTP/1.1\r\nHost: x\r\n\r\n";
        c.write_all(one.repeat(10).as_bytes()).unwrap();
        stalled.push(c); // never read
    }
    // Everyone else is still answered (get's read timeout only turns a hang into a failure).
    for _ in 0..8 {
        let (status, _, body) = get(s.port, "GET", "/");
        assert_eq!(
            (status, body.as_slice()),
            (200, &b"<!doctype html>hello"[..])
        );
    }
    drop(stalled);
    drop(s);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A bounded load on loopback: 20,000 requests from 8 clients, each a connection of its own (as
/// a browser without keep-alive makes them), every answer whole and right. The latency
/// quantiles are printed (`cargo test --test serve -- --nocapture`), not asserted: the machine
/// is shared.
#[test]
fn twenty_thousand_requests_from_eight_clients_are_all_answered() {
    let dir = site("load");
    let s = serve(&dir.join("site"), 0);
    let port = s.port;
    let clients: Vec<_> = (0..8)
        .map(|i| {
            std::thread::spawn(move || {
                let mut latencies = Vec::with_capacity(2_500);
                let mut failed = Vec::new();
                for j in 0..2_500 {
                    let (path, want): (&str, &[u8]) = match (i + j) % 3 {
                        0 => ("/", b"<!doctype html>hello"),
                        1 => ("/pkg/glue.js", b"export {}"),
                        _ => ("/pkg/engine.wasm", b"\0asm\x01\0\0\0"),
                    };
                    let t = std::time::Instant::now();
                    let (status, _, body) = get(port, "GET", path);
                    latencies.push(t.elapsed().as_secs_f64());
                    if status != 200 || body != want {
                        failed.push((path, status));
                    }
                }
                (latencies, failed)
            })
        })
        .collect();
    let mut all = Vec::new();
    for c in clients {
        let (latencies, failed) = c.join().unwrap();
        assert!(failed.is_empty(), "{failed:?}");
        all.extend(latencies);
    }
    assert_eq!(all.len(), 20_000);
    all.sort_by(f64::total_cmp);
    let q = |p: f64| all[((all.len() - 1) as f64 * p) as usize] * 1e3;
    eprintln!(
        "pulloff serve, 20,000 requests from 8 clients: median {:.3} ms, p99 {:.3} ms, max {:.3} ms",
        q(0.5),
        q(0.99),
        q(1.0)
    );
    drop(s);
    std::fs::remove_dir_all(&dir).unwrap();
}
