//! The port of a listening endpoint given as 0 (`tcp/0.0.0.0:0`): chosen here, before Zenoh
//! binds it, so that the coordinator can say which port it listens on.
//!
//! Why not ask Zenoh: its bound locators (`SessionInfo::locators`) are behind its `unstable`
//! feature and leave loopback addresses out. The kernel picks a free port for a socket
//! bound to port 0; the socket is closed and Zenoh binds the same port a moment later. In
//! that moment another process could take it: Zenoh then fails to listen and the coordinator
//! stops with that error, before any evaluation. Two jobs on one node never get the same
//! port while both hold it.

use anyhow::{Context, bail};
use std::net::{TcpListener, ToSocketAddrs};

/// `endpoint` with a port 0 replaced by a free one; any other endpoint as it is.
///
/// Only TCP-based links (`tcp/`, `tls/`) are resolved; `quic/HOST:0` and the like are
/// refused, since their port would stay unknown.
pub fn with_free_port(endpoint: &str) -> anyhow::Result<String> {
    let (link, rest) = endpoint.split_once('/').unwrap_or(("", endpoint));
    // Zenoh endpoints may carry ?config and #metadata after the address.
    let end = rest.find(['?', '#']).unwrap_or(rest.len());
    let (address, suffix) = rest.split_at(end);
    let Some((host, port)) = address.rsplit_once(':') else { return Ok(endpoint.to_string()) };
    if port != "0" {
        return Ok(endpoint.to_string());
    }
    if !matches!(link, "tcp" | "tls") {
        bail!(
            "listening on {endpoint}: port 0 (any free port) is supported for tcp/ and tls/ endpoints only; give {link}/ a port"
        );
    }
    let socket = (host.trim_matches(['[', ']']), 0)
        .to_socket_addrs()
        .with_context(|| format!("listening on {endpoint}: resolving {host}"))?
        .next()
        .with_context(|| format!("listening on {endpoint}: {host} has no address"))?;
    let port = TcpListener::bind(socket)
        .and_then(|l| l.local_addr())
        .with_context(|| format!("listening on {endpoint}: finding a free port on {host}"))?
        .port();
    Ok(format!("{link}/{host}:{port}{suffix}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn port_zero_becomes_a_free_port_and_others_stay() {
        let bound = with_free_port("tcp/127.0.0.1:0").unwrap();
        let port: u16 = bound.strip_prefix("tcp/127.0.0.1:").unwrap().parse().unwrap();
        assert_ne!(port, 0);
        // Free: it can be bound again now.
        TcpListener::bind(("127.0.0.1", port)).unwrap();
        let ipv6 = with_free_port("tls/[::1]:0#iface=lo").unwrap();
        assert!(ipv6.starts_with("tls/[::1]:") && ipv6.ends_with("#iface=lo"), "{ipv6}");
        assert!(!ipv6.contains(":0#"), "{ipv6}");
        for kept in ["tcp/0.0.0.0:7447", "tcp/localhost:10", "tls/10.0.0.5:7447?x=1"] {
            assert_eq!(with_free_port(kept).unwrap(), kept);
        }
    }

    #[test]
    fn a_port_zero_that_cannot_be_resolved_is_refused_by_name() {
        let e = with_free_port("quic/0.0.0.0:0").unwrap_err().to_string();
        assert!(e.contains("quic/0.0.0.0:0") && e.contains("tcp/ and tls/"), "{e}");
        let e = format!("{:#}", with_free_port("tcp/no-such-host.invalid:0").unwrap_err());
        assert!(e.contains("resolving no-such-host.invalid"), "{e}");
    }
}
