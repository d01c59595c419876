//! How [`OutputSettings`] are written in their file: each field by its name, and each
//! format box by its [`Format::settings_key`] as a boolean (`bvh = true`), in the file's
//! order of old (the format boxes in [`Format::SETTINGS_ORDER`], BVH's toes after BVH),
//! so that users' files, the README's keys and `shapestudio settings` stay as they were
//! while a new format needs nothing here.
//!
//! Reading goes through the derived reader (`OutputSettings::deserialize`, inherent by
//! `remote = "Self"`), handed the file's table with the format keys taken out: every
//! value is still read in place, so an error names its line and key as before.

use crate::model::OutputSettings;
use export::Format;
use serde::de::{DeserializeSeed, IntoDeserializer, MapAccess, Visitor};
use serde::ser::SerializeStruct;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;
use std::fmt;

/// The fields besides the format boxes, as written below.
const FIELDS: usize = 18;

impl Serialize for OutputSettings {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut file = s.serialize_struct("OutputSettings", FIELDS + Format::ALL.len())?;
        file.serialize_field("output_server", &self.output_server)?;
        file.serialize_field("server_address", &self.server_address)?;
        file.serialize_field("request_per_sample", &self.request_per_sample)?;
        file.serialize_field("allow_forwarding", &self.allow_forwarding)?;
        file.serialize_field("max_clients", &self.max_clients)?;
        file.serialize_field("max_clients_per_host", &self.max_clients_per_host)?;
        file.serialize_field("max_bytes_per_host", &self.max_bytes_per_host)?;
        file.serialize_field("client_timeout", &self.client_timeout)?;
        file.serialize_field("max_request_rate", &self.max_request_rate)?;
        file.serialize_field("trusted_network", &self.trusted_network)?;
        // by its command-line name, as the file reads it
        file.serialize_field("stream_format", &self.stream_format.map(Format::name))?;
        file.serialize_field("vmc", &self.vmc)?;
        file.serialize_field("vmc_rate", &self.vmc_rate)?;
        for format in Format::SETTINGS_ORDER {
            file.serialize_field(format.settings_key(), &self.checked(format))?;
            // beside its box, as in the dialog
            if format == Format::Bvh {
                file.serialize_field("bvh_toes", &self.bvh_toes)?;
            }
        }
        file.serialize_field("comma_delimited", &self.comma_delimited)?;
        file.serialize_field("serial_port_triggered", &self.serial_port_triggered)?;
        file.serialize_field("trigger", &self.trigger)?;
        file.serialize_field("remote_trigger_from", &self.remote_trigger_from)?;
        file.end()
    }
}

impl<'de> Deserialize<'de> for OutputSettings {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(SettingsVisitor)
    }
}

struct SettingsVisitor;

impl<'de> Visitor<'de> for SettingsVisitor {
    type Value = OutputSettings;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("struct OutputSettings")
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<OutputSettings, A::Error> {
        let mut boxes = FormatBoxes {
            map,
            checked: BTreeMap::new(),
        };
        // the inherent, derived reader: every field but the boxes
        let mut settings =
            OutputSettings::deserialize(serde::de::value::MapAccessDeserializer::new(&mut boxes))?;
        // a box the file lacks keeps its default, as every other option does
        for (format, checked) in boxes.checked {
            settings.set_checked(format, checked);
        }
        Ok(settings)
    }
}

/// The file's table with the format boxes' keys taken out (read as booleans into
/// `checked`) and the rest passed on.
struct FormatBoxes<A> {
    map: A,
    checked: BTreeMap<Format, bool>,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for FormatBoxes<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        while let Some(key) = self.map.next_key::<String>()? {
            match Format::ALL.into_iter().find(|f| f.settings_key() == key) {
                Some(format) => {
                    let checked = self.map.next_value::<bool>()?;
                    self.checked.insert(format, checked);
                }
                None => {
                    let key: serde::de::value::StringDeserializer<A::Error> =
                        key.into_deserializer();
                    return seed.deserialize(key).map(Some);
                }
            }
        }
        Ok(None)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
        self.map.next_value_seed(seed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::de::Error as _;

    /// The fields the derived reader takes: what it hands `deserialize_struct`.
    fn derived_fields() -> &'static [&'static str] {
        struct Fields;
        #[derive(Debug)]
        struct Named(&'static [&'static str]);
        impl fmt::Display for Named {
            fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "{:?}", self.0)
            }
        }
        impl std::error::Error for Named {}
        impl serde::de::Error for Named {
            fn custom<T: fmt::Display>(_: T) -> Self {
                Named(&[])
            }
        }
        impl<'de> Deserializer<'de> for Fields {
            type Error = Named;
            fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Named> {
                Err(Named::custom("not a struct"))
            }
            fn deserialize_struct<V: Visitor<'de>>(
                self,
                _: &'static str,
                fields: &'static [&'static str],
                _: V,
            ) -> Result<V::Value, Named> {
                Err(Named(fields))
            }
            serde::forward_to_deserialize_any! {
                bool i8 i16 i32 i64 u8 u16 u32 u64 f32 f64 char str string bytes byte_buf
                option unit unit_struct newtype_struct seq tuple tuple_struct map enum
                identifier ignored_any
            }
        }
        OutputSettings::deserialize(Fields).unwrap_err().0
    }

    #[test]
    fn every_field_is_written_once_and_each_box_by_its_key() {
        // every optional field present, so that none is left out of the table
        let table = toml::Table::try_from(OutputSettings::every_field()).unwrap();
        let mut written: Vec<&str> = table.keys().map(String::as_str).collect();
        let mut expected: Vec<&str> = derived_fields().to_vec();
        expected.extend(Format::ALL.map(Format::settings_key));
        written.sort();
        expected.sort();
        assert_eq!(written, expected, "a new field needs its line in serialize");
        assert_eq!(derived_fields().len(), FIELDS);
    }

    #[test]
    fn the_file_is_laid_out_as_it_always_was() {
        let text = toml::to_string(&OutputSettings::default()).unwrap();
        assert_eq!(
            text,
            "output_server = false\nserver_address = \"127.0.0.1:7000\"\n\
             request_per_sample = false\nallow_forwarding = false\nmax_clients = 256\n\
             client_timeout = 10.0\nmax_request_rate = 1000.0\ntrusted_network = false\n\
             vmc_rate = 60.0\nglobal_position_and_orientation = true\nc3d = false\n\
             bvh = true\nbvh_toes = false\nmotionbuilder = false\n\
             position_bend_twist = false\ncomma_delimited = false\n\
             serial_port_triggered = false\n\n[trigger]\ntape_trigger = false\n\
             stop_on_second_transition = true\nappend = false\nbase = \"takes/take\"\n\
             save_cartesian = false\nsave_joint_data = false\nexport = []\n"
        );
    }

    #[test]
    fn boxes_read_by_key_and_a_missing_box_keeps_its_default() {
        let settings: OutputSettings =
            toml::from_str("position_bend_twist = true\nbvh = false\nnonsense = 1\n").unwrap();
        // GPO is not in the file: checked, as by default; unknown keys are passed over
        assert_eq!(
            settings.formats,
            [Format::Gpo, Format::Pbt].into_iter().collect()
        );
        let text = toml::to_string(&settings).unwrap();
        assert_eq!(toml::from_str::<OutputSettings>(&text).unwrap(), settings);
        // a box's wrong value is named in place, as any other option's
        let error = toml::from_str::<OutputSettings>("bvh = 7\n").unwrap_err();
        assert_eq!(
            error.to_string(),
            "TOML parse error at line 1, column 7\n  |\n1 | bvh = 7\n  |       ^\n\
             invalid type: integer `7`, expected a boolean\n"
        );
        let error =
            toml::from_str::<OutputSettings>("output_server = true\nclient_timeout = inf\n")
                .unwrap_err();
        assert!(error.to_string().contains("line 2, column 18"), "{error}");
    }
}
