//! Who may ask, and what may be served: every request passes [`guard`] (the Host check
//! against DNS rebinding, the other-site check, the token from a header, the query or the
//! cookie), every answer leaves with the security headers, and [`inside`] keeps files to the
//! folder.

use crate::state::Shared;
use axum::extract::{Request, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::path::{Component, Path, PathBuf};

pub(crate) fn refusal(status: StatusCode, text: impl Into<String>) -> Response {
    // Closed after: a refused client does not keep a connection.
    (
        status,
        [(header::CONTENT_TYPE, "text/plain; charset=utf-8"), (header::CONNECTION, "close")],
        text.into(),
    )
        .into_response()
}

/// The page's own policy: its script, style and the folder's images, from here only.
pub(crate) const PAGE_POLICY: &str = "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";
/// The replay and the folder's files (HTML, SVG: they may hold scripts): run sandboxed, in an
/// origin of their own, so that they cannot read the dashboard with the user's cookie.
pub(crate) const FILE_POLICY: &str = "sandbox allow-scripts; default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src 'self' data:; frame-ancestors 'none'";

/// Every request passes here: the Host check, the other-site check and the token; every
/// answer, refusals included, leaves with the security headers.
pub(crate) async fn guard(State(shared): State<Shared>, request: Request, next: Next) -> Response {
    let path = request.uri().path().to_string();
    let mut response =
        match admit(&shared, request.headers(), request.uri().query().unwrap_or(""), &path) {
            Ok(from_query) => {
                let mut response = next.run(request).await;
                // The first load's token becomes a cookie, so the address bar can drop it and the
                // page's requests (assets, event stream, replay) carry it without a query.
                if let (true, Some(token)) = (from_query, &shared.token) {
                    let value = percent_encoding::utf8_percent_encode(
                        token,
                        percent_encoding::NON_ALPHANUMERIC,
                    );
                    if let Ok(v) = HeaderValue::from_str(&format!(
                        "{}={value}; Path=/; HttpOnly; SameSite=Strict",
                        shared.cookie
                    )) {
                        response.headers_mut().insert(header::SET_COOKIE, v);
                    }
                }
                response
            }
            Err(refused) => refused,
        };
    let headers = response.headers_mut();
    let policy =
        if path == "/viewer" || path.starts_with("/files/") { FILE_POLICY } else { PAGE_POLICY };
    headers.insert(header::CONTENT_SECURITY_POLICY, HeaderValue::from_static(policy));
    headers.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    headers.insert(header::REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
    headers.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    headers.insert("cross-origin-resource-policy", HeaderValue::from_static("same-origin"));
    response
}

/// Whether a request may pass; if so, whether its token came in the query.
pub(crate) fn admit(
    shared: &Shared,
    headers: &HeaderMap,
    query: &str,
    path: &str,
) -> Result<bool, Response> {
    if let Some(hosts) = &shared.hosts {
        let host = headers.get(header::HOST).and_then(|h| h.to_str().ok()).map(host_name);
        if !host.is_some_and(|h| hosts.contains(&h)) {
            // DNS rebinding: a page of another site that made its name point here.
            return Err(refusal(
                StatusCode::MISDIRECTED_REQUEST,
                "this dashboard listens on loopback and answers only to localhost, 127.0.0.1 and [::1]: open it by one of those names\n",
            ));
        }
    }
    // A browser says where a request comes from; another site may only link to the page.
    let site = headers.get("sec-fetch-site").and_then(|h| h.to_str().ok()).unwrap_or("");
    let navigation =
        headers.get("sec-fetch-mode").and_then(|h| h.to_str().ok()) == Some("navigate");
    if site == "cross-site" && !(path == "/" && navigation) {
        return Err(refusal(
            StatusCode::FORBIDDEN,
            "a request from another site is refused: open the dashboard's page itself\n",
        ));
    }
    let Some(token) = &shared.token else { return Ok(false) };
    let bearer = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .map(|t| t.as_bytes().to_vec());
    let in_query = query.split('&').find_map(|kv| kv.strip_prefix("token=")).map(decoded);
    let in_cookie = headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .find_map(|c| c.trim().strip_prefix(&*shared.cookie)?.strip_prefix('=').map(decoded));
    let from_query = bearer.is_none() && in_query.is_some();
    let given = bearer.or(in_query).or(in_cookie).unwrap_or_default();
    if same(&given, token.as_bytes()) {
        Ok(from_query)
    } else {
        Err(refusal(StatusCode::UNAUTHORIZED, "a token is needed: open the page as /?token=…\n"))
    }
}

/// A Host header's name without its port, lower case (`[::1]:8080` → `[::1]`).
pub(crate) fn host_name(host: &str) -> String {
    let host = host.trim().to_ascii_lowercase();
    if host.starts_with('[') {
        return host.split_inclusive(']').next().unwrap_or("").to_string();
    }
    match host.rsplit_once(':') {
        Some((name, port)) if port.bytes().all(|b| b.is_ascii_digit()) => name.to_string(),
        _ => host,
    }
}

/// A query or cookie value, percent-decoded as RFC 3986 says: `%2B` is `+`, and a `+` stays
/// a `+` (it means a space only in HTML forms).
pub(crate) fn decoded(value: &str) -> Vec<u8> {
    percent_encoding::percent_decode_str(value).collect()
}

/// Equal, in a time that does not depend on where they differ.
pub(crate) fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

/// `relative` inside `root`, or None: no `..`, no absolute path, and no symbolic link that
/// leads out of the folder.
pub fn inside(root: &Path, relative: &str) -> Option<PathBuf> {
    if !plain(relative) {
        return None;
    }
    let joined = root.join(relative).canonicalize().ok()?;
    joined.starts_with(root).then_some(joined)
}

/// Whether `relative` names a place below a folder: only plain names, no `..`, no root.
pub(crate) fn plain(relative: &str) -> bool {
    !relative.contains('\0')
        && Path::new(relative)
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data;
    use crate::server::{DashboardOptions, TOKEN_VARIABLE};
    use std::net::SocketAddr;

    #[test]
    fn only_paths_inside_the_folder_are_served() {
        let root = std::env::temp_dir().join(format!("dirloco-inside-{}", std::process::id()));
        std::fs::create_dir_all(root.join("run/best")).unwrap();
        std::fs::write(root.join("run/best/a.csv"), "x").unwrap();
        let root = root.canonicalize().unwrap();
        assert_eq!(inside(&root, "run/best/a.csv"), Some(root.join("run/best/a.csv")));
        for bad in
            ["../etc/passwd", "run/../../x", "/etc/passwd", "run/best/a.csv\0", "run/missing.csv"]
        {
            assert_eq!(inside(&root, bad), None, "{bad}");
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink("/etc", root.join("run/out")).unwrap();
            assert_eq!(inside(&root, "run/out/hostname"), None, "a link out of the folder");
        }
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn beyond_loopback_a_token_is_needed() {
        let exposed: SocketAddr = "0.0.0.0:0".parse().unwrap();
        let file = std::env::temp_dir().join(format!("dirloco-token-{}", std::process::id()));
        std::fs::write(&file, " s3cret\n").unwrap();
        assert_eq!(
            DashboardOptions::new(exposed, Some(&file)).unwrap().token.as_deref(),
            Some("s3cret")
        );
        std::fs::write(&file, "\n").unwrap();
        if std::env::var(TOKEN_VARIABLE).is_err() {
            let refused = DashboardOptions::new(exposed, Some(&file)).unwrap_err().to_string();
            assert!(refused.contains(TOKEN_VARIABLE) && refused.contains("ssh -L"), "{refused}");
        }
        assert!(DashboardOptions::new("127.0.0.1:0".parse().unwrap(), None).is_ok());
        let _ = std::fs::remove_file(file);
        assert!(same(b"abc", b"abc") && !same(b"abc", b"abd") && !same(b"abc", b"ab"));
    }

    #[test]
    fn a_token_is_percent_decoded_and_a_plus_stays_a_plus() {
        assert_eq!(decoded("ab%2Fcd%2Bef%3D%3D"), b"ab/cd+ef==");
        assert_eq!(decoded("ab/cd+ef=="), b"ab/cd+ef==");
        assert_eq!(decoded("a+b"), b"a+b");
        assert_eq!(decoded("%zz"), b"%zz", "a bad escape stays as it is, and so does not match");
    }

    #[test]
    fn a_host_is_named_without_its_port() {
        for (host, name) in [
            ("localhost:8080", "localhost"),
            ("LOCALHOST", "localhost"),
            ("127.0.0.1:1", "127.0.0.1"),
            ("[::1]:8080", "[::1]"),
            ("[::1]", "[::1]"),
            ("attacker.example", "attacker.example"),
            ("localhost.attacker.example:80", "localhost.attacker.example"),
        ] {
            assert_eq!(host_name(host), name, "{host}");
        }
    }

    #[test]
    fn a_paths_prefix_is_cut_from_errors() {
        assert_eq!(
            data::relative_to(
                Path::new("/home/u/runs"),
                "reading /home/u/runs/a/generations.csv: bad"
            ),
            "reading a/generations.csv: bad"
        );
    }
}
