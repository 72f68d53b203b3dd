//! Reading an internally tagged table (`{"kind": "cosine_ramp", "start_s": 10.2, ...}`) field
//! by field, so that an error keeps its place (`speed.start_s`).
//!
//! serde's derived `#[serde(tag = "kind")]` buffers the whole table before it reads a field, and
//! a wrong type inside the table then loses its key: serde_path_to_error names `speed`, not
//! `speed.speed_rad_s`. Here the value of `kind` is read as the variant of an externally tagged
//! twin of the enum (a `#[serde(remote)]` mirror, which the compiler keeps field for field in
//! step with the enum), and the variant's fields from the rest of the same map, as they come.
//! Only entries before `kind` are buffered (as JSON values; their errors name the key in the
//! message, not in the path), so a table with `kind` first, as the binding passes it, keeps
//! every path. Serialization is the derived one (`kind` first).

use serde::de::value::MapAccessDeserializer;
use serde::de::{
    self, DeserializeSeed, Deserializer, EnumAccess, IntoDeserializer, MapAccess, VariantAccess,
};
use serde_json::Value;
use std::fmt;
use std::marker::PhantomData;

/// The tag key of every tagged table.
pub const TAG: &str = "kind";

/// An enum read from a tagged table through its externally tagged mirror.
pub trait Tagged<'de>: Sized {
    /// What the table is, for the error of a value that is no table.
    const WHAT: &'static str;
    /// The mirror's derived `deserialize`.
    fn externally<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error>;
}

/// The body of `Deserialize::deserialize` of a [`Tagged`] enum.
pub fn deserialize<'de, D: Deserializer<'de>, T: Tagged<'de>>(
    deserializer: D,
) -> Result<T, D::Error> {
    deserializer.deserialize_map(TableVisitor(PhantomData))
}

struct TableVisitor<T>(PhantomData<T>);

impl<'de, T: Tagged<'de>> de::Visitor<'de> for TableVisitor<T> {
    type Value = T;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a table ({})", T::WHAT)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<T, A::Error> {
        let mut before = Vec::new();
        while let Some(key) = map.next_key::<String>()? {
            if key == TAG {
                return T::externally(KindFirst {
                    rest: Rest {
                        before: before.into_iter(),
                        pending: None,
                        map,
                    },
                });
            }
            before.push((key, map.next_value::<Value>()?));
        }
        Err(de::Error::missing_field(TAG))
    }
}

/// The map after its `kind` key, as an externally tagged enum.
struct KindFirst<A> {
    rest: Rest<A>,
}

/// The entries other than `kind`: those buffered before it, then the rest of the map.
struct Rest<A> {
    before: std::vec::IntoIter<(String, Value)>,
    pending: Option<(String, Value)>,
    map: A,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for Rest<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        match self.before.next() {
            Some((key, value)) => {
                let k = seed.deserialize(key.as_str().into_deserializer())?;
                self.pending = Some((key, value));
                Ok(Some(k))
            }
            None => self.map.next_key_seed(seed),
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
        match self.pending.take() {
            Some((key, value)) => seed
                .deserialize(value)
                .map_err(|e| de::Error::custom(format_args!("invalid {key}: {e}"))),
            None => self.map.next_value_seed(seed),
        }
    }
}

impl<'de, A: MapAccess<'de>> Deserializer<'de> for KindFirst<A> {
    type Error = A::Error;

    fn deserialize_any<V: de::Visitor<'de>>(self, _: V) -> Result<V::Value, A::Error> {
        Err(de::Error::custom("a tagged table is read as an enum"))
    }

    fn deserialize_enum<V: de::Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, A::Error> {
        visitor.visit_enum(self)
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map struct identifier
        ignored_any
    }
}

impl<'de, A: MapAccess<'de>> EnumAccess<'de> for KindFirst<A> {
    type Error = A::Error;
    type Variant = Self;

    /// The variant is the value of `kind`, read through the map so that its error is at `kind`.
    fn variant_seed<S: DeserializeSeed<'de>>(
        mut self,
        seed: S,
    ) -> Result<(S::Value, Self), A::Error> {
        let variant = self.rest.map.next_value_seed(seed)?;
        Ok((variant, self))
    }
}

impl<'de, A: MapAccess<'de>> VariantAccess<'de> for KindFirst<A> {
    type Error = A::Error;

    fn unit_variant(mut self) -> Result<(), A::Error> {
        match self.rest.next_key::<String>()? {
            None => Ok(()),
            Some(key) => Err(de::Error::unknown_field(&key, &[])),
        }
    }

    fn newtype_variant_seed<S: DeserializeSeed<'de>>(self, seed: S) -> Result<S::Value, A::Error> {
        seed.deserialize(MapAccessDeserializer::new(self.rest))
    }

    fn tuple_variant<V: de::Visitor<'de>>(self, _: usize, _: V) -> Result<V::Value, A::Error> {
        Err(de::Error::custom("a tagged table has no tuple variants"))
    }

    fn struct_variant<V: de::Visitor<'de>>(
        self,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, A::Error> {
        visitor.visit_map(self.rest)
    }
}
