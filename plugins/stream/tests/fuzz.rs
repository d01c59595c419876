//! Property-based fuzzing of the output server's six-byte client request: arbitrary
//! datagrams, and valid requests mutated. It must never panic nor allocate, and what it
//! accepts is exactly one single host's address and port, which encodes back to the
//! request.
//!
//! Long run: `FUZZ_CASES=1000000 cargo test --release -p shapestudio-stream --test fuzz -- --ignored --nocapture`.

#[path = "../../shapewrap/tests/fuzz/support.rs"]
mod support;

use proptest::collection::vec;
use proptest::prelude::*;
use std::net::{Ipv4Addr, SocketAddrV4};
use stream::request::{decode_request, encode_request, REQUEST_LEN};
use support::{bounded, fuzz, long_cases, mutate, mutations};

fn check_request(bytes: &[u8]) -> bool {
    // a request is answered for every datagram: it takes no memory at all
    let Ok(address) = bounded(bytes, 0, || decode_request(bytes)) else {
        return false;
    };
    assert_eq!(bytes.len(), REQUEST_LEN);
    assert_eq!(&encode_request(address)[..], bytes);
    assert_ne!(address.port(), 0);
    let ip = address.ip();
    assert!(
        !ip.is_unspecified() && !ip.is_broadcast() && !ip.is_multicast(),
        "{ip}"
    );
    true
}

fn arbitrary(cases: u32) {
    fuzz(
        "output server request, arbitrary datagrams",
        cases,
        prop_oneof![vec(any::<u8>(), 0..16), vec(any::<u8>(), REQUEST_LEN)],
        |bytes| check_request(&bytes),
    );
}

fn structured(cases: u32) {
    let address = (
        prop_oneof![
            any::<u32>().prop_map(Ipv4Addr::from),
            Just(Ipv4Addr::LOCALHOST),
            Just(Ipv4Addr::UNSPECIFIED),
            Just(Ipv4Addr::BROADCAST),
            (224..=239u8, any::<[u8; 3]>()).prop_map(|(a, [b, c, d])| Ipv4Addr::new(a, b, c, d)),
        ],
        prop_oneof![any::<u16>(), Just(0u16), Just(5000u16)],
    );
    fuzz(
        "output server request, valid requests mutated",
        cases,
        (address, mutations(2)),
        |((ip, port), mutations)| {
            let mut bytes = encode_request(SocketAddrV4::new(ip, port)).to_vec();
            mutate(&mut bytes, &mutations);
            let accepted = check_request(&bytes);
            if mutations.is_empty() {
                // exactly the single hosts' addresses with a port are served
                let single = !(ip.is_unspecified() || ip.is_broadcast() || ip.is_multicast());
                assert_eq!(accepted, single && port != 0, "{ip}:{port}");
            }
            accepted
        },
    );
}

#[test]
fn fuzz_request() {
    arbitrary(support::SHORT_CASES);
    structured(support::SHORT_CASES);
}

#[test]
#[ignore = "long fuzz run: FUZZ_CASES inputs (default 10^6), in release"]
fn fuzz_request_long() {
    arbitrary(long_cases());
    structured(long_cases());
}
