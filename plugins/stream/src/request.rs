//! The output server's client request (the manual's "Output Settings"): six bytes, the
//! four bytes of the IPv4 address the client listens on, then its port as
//! 256 × byte 5 + byte 6.

use std::net::{Ipv4Addr, SocketAddrV4};

pub const REQUEST_LEN: usize = 6;

/// The request naming `address`.
pub fn encode_request(address: SocketAddrV4) -> [u8; REQUEST_LEN] {
    let [a, b, c, d] = address.ip().octets();
    let [high, low] = address.port().to_be_bytes();
    [a, b, c, d, high, low]
}

/// Where a request asks for the data to go, or why it is not a request.
pub fn decode_request(bytes: &[u8]) -> Result<SocketAddrV4, &'static str> {
    let &[a, b, c, d, high, low] = bytes else {
        return Err("not 6 bytes");
    };
    let ip = Ipv4Addr::new(a, b, c, d);
    let port = u16::from_be_bytes([high, low]);
    if port == 0 {
        return Err("port 0");
    }
    if ip.is_unspecified() || ip.is_broadcast() || ip.is_multicast() {
        // never a single listener: sending there would reach many hosts or none
        return Err("not a single host's address");
    }
    Ok(SocketAddrV4::new(ip, port))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_manuals_example() {
        // 127.0.0.1, port 256 × 19 + 136 = 5000
        let request = [127, 0, 0, 1, 19, 136];
        let address = decode_request(&request).unwrap();
        assert_eq!(address, "127.0.0.1:5000".parse().unwrap());
        assert_eq!(encode_request(address), request);
    }

    #[test]
    fn malformed_requests() {
        for bad in [
            &[][..],
            &[127, 0, 0, 1, 19],
            &[127, 0, 0, 1, 19, 136, 0],
            &[127, 0, 0, 1, 0, 0],
            &[0, 0, 0, 0, 19, 136],
            &[255, 255, 255, 255, 19, 136],
            &[224, 0, 0, 1, 19, 136],
        ] {
            assert!(decode_request(bad).is_err(), "{bad:?}");
        }
    }
}
