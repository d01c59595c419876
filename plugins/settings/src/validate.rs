//! What the settings file may hold: the ranges of its numbers, checked as the file is
//! read, so that loaded settings always make a working capture; and the formats by
//! their command-line names. The ranges are the consts here, which the command line's
//! parsers (and the dialog's fields) take too, so that the file and the flags refuse
//! the same values.

use export::Format;
use serde::{Deserialize, Deserializer};
use std::ops::RangeInclusive;

/// The triggered take's time limit, as the CLI's `--stop-after-seconds` takes it: a
/// take of no time records nothing, and a `Duration` cannot hold every f64 (1e300 in
/// the file once crashed the capture at every launch).
pub const STOP_AFTER_SECONDS: RangeInclusive<f64> = 0.01..=1.0e6;

/// The output server's client timeout, as the CLI's `--client-timeout` takes it.
pub const CLIENT_TIMEOUT_SECONDS: RangeInclusive<f64> = 0.1..=86_400.0;

/// Requests a second from one address, as the CLI's `--max-request-rate` takes it.
pub const REQUEST_RATE: RangeInclusive<f64> = 1.0..=1.0e6;

/// VMC bundles a second, as the CLI's `--vmc-rate` takes it (the range of every rate).
pub const VMC_RATE: RangeInclusive<f64> = 1.0..=1000.0;

/// The least a byte cap per host may be, as the CLI's `--max-bytes-per-host` takes it.
pub const MIN_BYTES_PER_HOST: u64 = 1_000;

/// The least `max_clients` and `max_clients_per_host` may be, as the CLI's
/// `--max-clients` and `--max-clients-per-host` take them: 0 would refuse every client.
pub const MIN_CLIENTS: usize = 1;

/// The least a triggered take's sample limit may be, as the CLI's
/// `--stop-after-samples` takes it: a take of no samples records nothing.
pub const MIN_STOP_AFTER_SAMPLES: u64 = 1;

fn in_range<E: serde::de::Error>(
    key: &str,
    value: f64,
    range: &RangeInclusive<f64>,
    unit: &str,
) -> Result<f64, E> {
    if range.contains(&value) {
        Ok(value)
    } else {
        Err(E::custom(format!(
            "{key} = {value:?}: not from {} to {} {unit}",
            range.start(),
            range.end()
        )))
    }
}

pub(crate) fn stop_after_seconds<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    Option::<f64>::deserialize(d)?
        .map(|s| in_range("stop_after_seconds", s, &STOP_AFTER_SECONDS, "seconds"))
        .transpose()
}

pub(crate) fn client_timeout<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(
        "client_timeout",
        f64::deserialize(d)?,
        &CLIENT_TIMEOUT_SECONDS,
        "seconds",
    )
}

pub(crate) fn request_rate<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(
        "max_request_rate",
        f64::deserialize(d)?,
        &REQUEST_RATE,
        "requests a second",
    )
}

pub(crate) fn vmc_rate<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range("vmc_rate", f64::deserialize(d)?, &VMC_RATE, "Hz")
}

/// `key = n` clients, refused below [`MIN_CLIENTS`].
fn clients<E: serde::de::Error>(key: &str, n: usize) -> Result<usize, E> {
    if n < MIN_CLIENTS {
        return Err(E::custom(format!(
            "{key} = {n} would refuse every client (at least {MIN_CLIENTS})"
        )));
    }
    Ok(n)
}

pub(crate) fn max_clients<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    clients("max_clients", usize::deserialize(d)?)
}

pub(crate) fn clients_per_host<'de, D: Deserializer<'de>>(d: D) -> Result<Option<usize>, D::Error> {
    Option::<usize>::deserialize(d)?
        .map(|n| clients("max_clients_per_host", n))
        .transpose()
}

pub(crate) fn stop_after_samples<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
    match Option::<u64>::deserialize(d)? {
        Some(n) if n < MIN_STOP_AFTER_SAMPLES => Err(serde::de::Error::custom(format!(
            "stop_after_samples = {n} would record nothing (at least {MIN_STOP_AFTER_SAMPLES})"
        ))),
        n => Ok(n),
    }
}

pub(crate) fn bytes_per_host<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
    match Option::<u64>::deserialize(d)? {
        Some(n) if n < MIN_BYTES_PER_HOST => Err(serde::de::Error::custom(format!(
            "max_bytes_per_host = {n}: at least {MIN_BYTES_PER_HOST} bytes a second"
        ))),
        n => Ok(n),
    }
}

/// A format by its command-line name (`gpo`, `bvh`, …).
fn format_named<E: serde::de::Error>(name: &str) -> Result<Format, E> {
    Format::ALL
        .into_iter()
        .find(|f| f.name() == name)
        .ok_or_else(|| {
            let names: Vec<&str> = Format::ALL.iter().map(|f| f.name()).collect();
            E::custom(format!(
                "`{name}` is not a format (one of {})",
                names.join(", ")
            ))
        })
}

/// `stream_format`: a format the output server can send, by name.
pub(crate) fn streamed_format<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Format>, D::Error> {
    let Some(name) = Option::<String>::deserialize(d)? else {
        return Ok(None);
    };
    let format = format_named(&name)?;
    stream::streamed(format)
        .map(Some)
        .map_err(|e| serde::de::Error::custom(format!("stream_format = {name:?}: {e}")))
}

/// `trigger.export`: formats by name.
pub(crate) mod formats {
    use super::*;

    pub fn serialize<S: serde::Serializer>(formats: &[Format], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(formats.iter().map(|f| f.name()))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Format>, D::Error> {
        Vec::<String>::deserialize(d)?
            .iter()
            .map(|name| format_named(name))
            .collect()
    }
}
