//! JSON-lines plumbing for the pure-algorithm commands (SPEC section 6): one JSON line in,
//! one JSON line out, in order. A bad line gives `{"error": "...", "line": N}` on that
//! line, the other lines are still answered, and the exit code is 1 at the end.
//!
//! Input is strict. Each line must be valid UTF-8 holding one JSON object whose keys are
//! the input type's fields (found from its `Deserialize` implementation, so the list
//! cannot drift from the struct) or `"id"`; an unknown or repeated key is an error naming
//! it and the known ones. `"id"` (a string or a number) is copied byte for byte into
//! that line's answer, error or not, so results can be joined to their inputs.
//!
//! Output is finite: every answer is walked by a checking serializer before it is
//! written, and one holding NaN or ±∞ (which serde_json would print as `null`) is an
//! error line naming the field. `null` therefore appears only where a command's output
//! type has an `Option` that is `None`, i.e. where its documentation defines it.
//!
//! Reading stops only at end of input or a read error; every write error is returned.

use serde::de::{self, DeserializeOwned, Deserializer, MapAccess, Visitor};
use serde::ser::{self, Serialize, Serializer};
use serde_json::value::RawValue;
use std::fmt;
use std::io::{self, BufRead, BufWriter, IsTerminal, Write};
use std::process::ExitCode;

/// The input key that is echoed, not interpreted.
pub const ID_KEY: &str = "id";

/// Answer every line of stdin with `answer`, writing one JSON line each to stdout.
///
/// `answer` gets the parsed input and returns the output object or an error message.
/// Returns exit code 0 when every line was answered, 1 when any line failed.
pub fn run<I, O, F>(answer: F) -> anyhow::Result<ExitCode>
where
    I: DeserializeOwned,
    O: Serialize,
    F: FnMut(I) -> anyhow::Result<O>,
{
    let stdin = io::stdin();
    let interactive = stdin.is_terminal();
    let mut out = BufWriter::new(io::stdout().lock());
    // Read errors carry their own message; a bare I/O error can only come from a write.
    let on_stdout = |e: anyhow::Error| match e.downcast::<io::Error>() {
        Ok(io) => anyhow::anyhow!("writing to standard output: {io}"),
        Err(e) => e,
    };
    let failed = process(stdin.lock(), &mut out, interactive, answer).map_err(on_stdout)?;
    out.flush()
        .map_err(|e| anyhow::anyhow!("writing to standard output: {e}"))?;
    if failed > 0 {
        note!("radnav: {failed} input line(s) could not be answered");
        Ok(ExitCode::from(1))
    } else {
        Ok(ExitCode::SUCCESS)
    }
}

/// Answer every line of `input` on `out` (flushing after each line when `flush_each`);
/// returns the number of lines answered with an error object.
pub fn process<I, O, F, R, W>(
    mut input: R,
    out: &mut W,
    flush_each: bool,
    mut answer: F,
) -> anyhow::Result<usize>
where
    I: DeserializeOwned,
    O: Serialize,
    F: FnMut(I) -> anyhow::Result<O>,
    R: BufRead,
    W: Write,
{
    let fields = input_fields::<I>();
    let mut failed = 0usize;
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    loop {
        buf.clear();
        let n = input
            .read_until(b'\n', &mut buf)
            .map_err(|e| anyhow::anyhow!("reading stdin line {}: {e}", line_no + 1))?;
        if n == 0 {
            break;
        }
        line_no += 1;
        let mut line = buf.as_slice();
        if let Some(l) = line.strip_suffix(b"\n") {
            line = l.strip_suffix(b"\r").unwrap_or(l);
        }
        let (text, ok) = answer_line(line, line_no, fields, &mut answer);
        failed += usize::from(!ok);
        out.write_all(&text)?;
        out.write_all(b"\n")?;
        if flush_each {
            out.flush()?;
        }
    }
    Ok(failed)
}

/// One line's answer (without the newline) and whether it is an answer rather than an
/// error object. `line` is the raw line without its line terminator, `fields` the input
/// type's keys.
pub fn answer_line<I, O, F>(
    line: &[u8],
    line_no: usize,
    fields: &[&str],
    answer: &mut F,
) -> (Vec<u8>, bool)
where
    I: DeserializeOwned,
    O: Serialize,
    F: FnMut(I) -> anyhow::Result<O>,
{
    let mut id = None;
    let body = parse_line(line, fields, &mut id).and_then(|inp: I| {
        let o = answer(inp)?;
        check_finite(&o)?;
        Ok(serde_json::to_vec(&Line { id, body: &o })?)
    });
    match body {
        Ok(text) => (text, true),
        Err(e) => {
            let err = ErrorBody {
                error: format!("line {line_no}: {e:#}"),
                line: line_no,
            };
            let text = serde_json::to_vec(&Line { id, body: &err })
                .expect("an error object of a string and an integer serialises");
            (text, false)
        }
    }
}

/// Decode one line into the input type, with the strict checks of the module
/// documentation; `id` receives the line's valid `"id"` as soon as it is known, so an
/// error found later still echoes it.
fn parse_line<'a, I: DeserializeOwned>(
    line: &'a [u8],
    fields: &[&str],
    id: &mut Option<&'a RawValue>,
) -> anyhow::Result<I> {
    let text = std::str::from_utf8(line).map_err(|e| {
        anyhow::anyhow!(
            "not valid UTF-8 (invalid byte at offset {}): expected one JSON object",
            e.valid_up_to()
        )
    })?;
    if text.trim().is_empty() {
        anyhow::bail!("empty line: expected one JSON object");
    }
    let Members(members) =
        serde_json::from_str(text).map_err(|e| anyhow::anyhow!("invalid input: {e}"))?;
    if let Some((_, raw)) = members.iter().find(|(k, _)| k == ID_KEY) {
        if !is_id(raw) {
            anyhow::bail!(
                "invalid input: \"{ID_KEY}\" must be a string or a finite number, got {}",
                excerpt(raw.get())
            );
        }
        *id = Some(*raw);
    }
    for (i, (k, _)) in members.iter().enumerate() {
        if members[..i].iter().any(|(p, _)| p == k) {
            anyhow::bail!("invalid input: duplicate field `{}`", excerpt(k));
        }
    }
    let unknown: Vec<&str> = members
        .iter()
        .map(|(k, _)| k.as_str())
        .filter(|k| *k != ID_KEY && !fields.contains(k))
        .collect();
    if !unknown.is_empty() {
        let quote = |v: &[&str]| {
            v.iter()
                .map(|k| format!("`{}`", excerpt(k)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut known = fields.to_vec();
        known.push(ID_KEY);
        anyhow::bail!(
            "invalid input: unknown field{} {}; the known fields are {}",
            if unknown.len() > 1 { "s" } else { "" },
            quote(&unknown),
            quote(&known)
        );
    }
    serde_json::from_str::<I>(text).map_err(|e| anyhow::anyhow!("invalid input: {e}"))
}

/// The start of `text` for an error message: at most 40 characters, "…" if cut.
fn excerpt(text: &str) -> String {
    match text.char_indices().nth(40) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

/// Whether an `"id"` value is a string or a number that parses to a finite value.
fn is_id(raw: &RawValue) -> bool {
    match serde_json::from_str::<serde_json::Value>(raw.get()) {
        Ok(serde_json::Value::String(_)) => true,
        Ok(serde_json::Value::Number(n)) => n.as_f64().is_some_and(f64::is_finite),
        _ => false,
    }
}

/// An output line: the echoed `"id"` (if any) followed by the answer's own fields.
#[derive(serde::Serialize)]
struct Line<'a, B: Serialize> {
    #[serde(skip_serializing_if = "Option::is_none")]
    id: Option<&'a RawValue>,
    #[serde(flatten)]
    body: &'a B,
}

#[derive(serde::Serialize)]
struct ErrorBody {
    error: String,
    line: usize,
}

/// The members of a JSON object in input order, duplicates kept, values unparsed.
struct Members<'a>(Vec<(String, &'a RawValue)>);

impl<'de> de::Deserialize<'de> for Members<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Members<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("one JSON object per line")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut v = Vec::new();
                while let Some(entry) = map.next_entry::<String, &'de RawValue>()? {
                    v.push(entry);
                }
                Ok(Members(v))
            }
        }
        d.deserialize_map(V)
    }
}

/// The field names of a struct input type, read from its derived `Deserialize` (which
/// hands them to `deserialize_struct`); empty for a type that is not a struct.
pub fn input_fields<I: DeserializeOwned>() -> &'static [&'static str] {
    struct Probe(&'static [&'static str]);
    impl<'de> Deserializer<'de> for &mut Probe {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            _visitor: V,
        ) -> Result<V::Value, Self::Error> {
            self.0 = fields;
            Err(de::Error::custom("fields read"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    let mut probe = Probe(&[]);
    let _ = I::deserialize(&mut probe);
    probe.0
}

/// A number in an answer that is NaN or ±∞, with the path of the field that holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct NonFinite(String);

impl fmt::Display for NonFinite {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NonFinite {}

impl ser::Error for NonFinite {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        NonFinite(msg.to_string())
    }
}

/// Check that every floating-point number in `value`'s serialisation is finite; the
/// error names the first field that is not (e.g. `velocity_mps[0] is inf`).
pub fn check_finite<T: Serialize + ?Sized>(value: &T) -> Result<(), NonFinite> {
    value.serialize(&mut Checker {
        path: String::new(),
    })
}

/// A serializer that produces nothing and fails on the first non-finite float.
struct Checker {
    path: String,
}

impl Checker {
    fn float(&self, v: f64) -> Result<(), NonFinite> {
        if v.is_finite() {
            Ok(())
        } else {
            let at = if self.path.is_empty() {
                "the answer"
            } else {
                &self.path
            };
            Err(NonFinite(format!(
                "{at} is {v}: the answer is not a finite number (overflow or a degenerate input)"
            )))
        }
    }

    /// Check `value` with `segment` appended to the path.
    fn visit<T: Serialize + ?Sized>(&mut self, segment: &str, value: &T) -> Result<(), NonFinite> {
        let len = self.path.len();
        if !self.path.is_empty() && !segment.starts_with('[') {
            self.path.push('.');
        }
        self.path.push_str(segment);
        let r = value.serialize(&mut *self);
        self.path.truncate(len);
        r
    }
}

/// A compound value under check: the checker and the next element index.
struct Compound<'a> {
    c: &'a mut Checker,
    index: usize,
}

impl Compound<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NonFinite> {
        let seg = format!("[{}]", self.index);
        self.index += 1;
        self.c.visit(&seg, value)
    }
}

impl<'a> Serializer for &'a mut Checker {
    type Ok = ();
    type Error = NonFinite;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    fn serialize_bool(self, _: bool) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_i8(self, _: i8) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_i16(self, _: i16) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_i32(self, _: i32) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_i64(self, _: i64) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_i128(self, _: i128) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_u8(self, _: u8) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_u16(self, _: u16) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_u32(self, _: u32) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_u64(self, _: u64) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_u128(self, _: u128) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_f32(self, v: f32) -> Result<(), NonFinite> {
        self.float(f64::from(v))
    }
    fn serialize_f64(self, v: f64) -> Result<(), NonFinite> {
        self.float(v)
    }
    fn serialize_char(self, _: char) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_str(self, _: &str) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_none(self) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), NonFinite> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<(), NonFinite> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<(), NonFinite> {
        self.visit(variant, value)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound { c: self, index: 0 })
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound { c: self, index: 0 })
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound { c: self, index: 0 })
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound { c: self, index: 0 })
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound { c: self, index: 0 })
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound { c: self, index: 0 })
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound { c: self, index: 0 })
    }
}

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = NonFinite;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NonFinite> {
        self.element(value)
    }
    fn end(self) -> Result<(), NonFinite> {
        Ok(())
    }
}

impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = NonFinite;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NonFinite> {
        self.element(value)
    }
    fn end(self) -> Result<(), NonFinite> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = NonFinite;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NonFinite> {
        self.element(value)
    }
    fn end(self) -> Result<(), NonFinite> {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = NonFinite;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NonFinite> {
        self.element(value)
    }
    fn end(self) -> Result<(), NonFinite> {
        Ok(())
    }
}

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = NonFinite;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), NonFinite> {
        key.serialize(&mut *self.c)
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NonFinite> {
        self.element(value)
    }
    fn end(self) -> Result<(), NonFinite> {
        Ok(())
    }
}

impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = NonFinite;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), NonFinite> {
        self.c.visit(key, value)
    }
    fn end(self) -> Result<(), NonFinite> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = NonFinite;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), NonFinite> {
        self.c.visit(key, value)
    }
    fn end(self) -> Result<(), NonFinite> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[derive(serde::Deserialize, Debug)]
    struct In {
        y: f64,
        #[serde(default)]
        z: Option<Vec<f64>>,
    }

    #[derive(serde::Serialize)]
    struct Out {
        a: f64,
        b: [Option<f64>; 2],
        inner: Inner,
    }

    #[derive(serde::Serialize)]
    struct Inner {
        c: Vec<f64>,
    }

    fn run_lines(input: &[u8]) -> (Vec<serde_json::Value>, usize) {
        let mut out = Vec::new();
        let failed = process(input, &mut out, false, |i: In| {
            Ok(Out {
                a: i.y * 1e300,
                b: [None, Some(i.y)],
                inner: Inner {
                    c: i.z.unwrap_or_default(),
                },
            })
        })
        .unwrap();
        let lines = out
            .split(|b| *b == b'\n')
            .filter(|l| !l.is_empty())
            .map(|l| serde_json::from_slice(l).unwrap())
            .collect();
        (lines, failed)
    }

    #[test]
    fn fields_are_read_from_the_struct() {
        assert_eq!(input_fields::<In>(), &["y", "z"]);
        assert!(input_fields::<f64>().is_empty());
    }

    #[test]
    fn finite_check_names_the_field() {
        let o = Out {
            a: 1.0,
            b: [None, Some(2.0)],
            inner: Inner {
                c: vec![1.0, f64::NEG_INFINITY],
            },
        };
        let e = check_finite(&o).unwrap_err().to_string();
        assert!(e.starts_with("inner.c[1] is -inf"), "{e}");
        let o = Out {
            a: 1.0,
            b: [Some(f64::NAN), None],
            inner: Inner { c: vec![] },
        };
        assert!(check_finite(&o)
            .unwrap_err()
            .to_string()
            .starts_with("b[0] is NaN"));
        assert!(check_finite(&[1.0, 2.0]).is_ok());
        assert!(check_finite(&f64::INFINITY).is_err());
    }

    #[test]
    fn strict_lines_and_echoed_ids() {
        let input = b"{\"y\": 1, \"id\": \"a\\u0041\"}\n\
            {\"y\": 1, \"w\": 2, \"id\": 7}\n\
            \xff\xfe\n\
            [1, 2]\n\
            {\"y\": 1e10, \"id\": 1.50}\n\
            {\"y\": 1, \"y\": 2}\n\
            {\"y\": 1, \"id\": [1]}\n\
            {\"y\": 2}";
        let (lines, failed) = run_lines(input);
        assert_eq!(lines.len(), 8);
        assert_eq!(failed, 6);
        assert_eq!(lines[0]["id"], "aA");
        assert_eq!(lines[0]["b"][0], serde_json::Value::Null);
        let e = lines[1]["error"].as_str().unwrap();
        assert!(
            e.contains("unknown field `w`") && e.contains("`y`, `z`, `id`"),
            "{e}"
        );
        assert_eq!(lines[1]["id"], 7);
        assert!(lines[2]["error"].as_str().unwrap().contains("UTF-8"));
        assert!(lines[3]["error"].as_str().unwrap().contains("JSON object"));
        assert!(lines[4]["error"]
            .as_str()
            .unwrap()
            .starts_with("line 5: a is inf"));
        assert_eq!(lines[4]["id"], 1.5);
        assert!(lines[5]["error"]
            .as_str()
            .unwrap()
            .contains("duplicate field `y`"));
        assert!(lines[6]["error"]
            .as_str()
            .unwrap()
            .contains("string or a finite number"));
        assert!(lines[6].get("id").is_none());
        assert_eq!(lines[7]["a"], 2e300);
        assert_eq!(lines[7]["line"], serde_json::Value::Null);
    }

    /// A line for the property test: valid, near-valid or arbitrary bytes.
    fn any_line() -> impl Strategy<Value = Vec<u8>> {
        let id = prop_oneof![
            Just(String::new()),
            "[a-z0-9]{0,6}".prop_map(|s| format!("\"id\": \"{s}\", ")),
            any::<i64>().prop_map(|n| format!("\"id\": {n}, ")),
            any::<f64>().prop_map(|x| format!("\"id\": {x:e}, ")),
            Just("\"id\": null, ".to_string()),
            Just("\"id\": {\"a\": 1}, ".to_string()),
        ];
        let y = prop_oneof![
            any::<f64>().prop_map(|x| format!("{x:e}")),
            (-1e6..1e6f64).prop_map(|x| format!("{x}")),
            Just("1e400".to_string()),
            Just("\"1\"".to_string()),
        ];
        let extra = prop_oneof![
            Just(String::new()),
            Just(", \"z\": [1, 2]".to_string()),
            Just(", \"w\": 1".to_string()),
            Just(", \"y\": 2".to_string()),
        ];
        prop_oneof![
            (id, y, extra).prop_map(|(i, y, e)| format!("{{{i}\"y\": {y}{e}}}").into_bytes()),
            proptest::collection::vec(
                any::<u8>().prop_filter("no newline", |b| *b != b'\n'),
                0..40
            ),
        ]
    }

    proptest::proptest! {
        /// Whatever the input, every line gets exactly one JSON object back, in order: an
        /// answer with finite numbers, or an error object with that line's number; a valid
        /// id is echoed either way, and the failure count is the number of error lines.
        #[test]
        fn one_json_object_per_line(lines in proptest::collection::vec(any_line(), 1..12)) {
            let mut input = lines.join(&b'\n');
            input.push(b'\n');
            let mut out = Vec::new();
            let failed = process(&input[..], &mut out, false, |i: In| {
                Ok(Out { a: i.y * 1e10, b: [None, Some(i.y)], inner: Inner { c: i.z.unwrap_or_default() } })
            })
            .unwrap();
            let text = String::from_utf8(out).unwrap();
            let got: Vec<serde_json::Value> =
                text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
            prop_assert_eq!(got.len(), lines.len());
            let mut errors = 0;
            for (n, (o, line)) in got.iter().zip(&lines).enumerate() {
                prop_assert!(o.is_object());
                if let Some(e) = o.get("error") {
                    errors += 1;
                    prop_assert_eq!(&o["line"], n + 1);
                    let prefix = format!("line {}: ", n + 1);
                    prop_assert!(e.as_str().unwrap().starts_with(&prefix));
                } else {
                    let v: serde_json::Value = serde_json::from_slice(line).unwrap();
                    prop_assert_eq!(&o["b"][1], &v["y"]);
                    prop_assert!(o["a"].is_number());
                    prop_assert_eq!(o.get("id"), v.get("id"));
                }
                if let Some(id) = o.get("id") {
                    prop_assert!(id.is_string() || id.is_number());
                }
            }
            prop_assert_eq!(errors, failed);
        }
    }

    #[test]
    fn id_is_copied_byte_for_byte() {
        let mut out = Vec::new();
        process(
            &b"{\"id\": 1.50e0, \"y\": 0}\n{ \"id\" :\"x\\/y\" , \"y\": 0}\n"[..],
            &mut out,
            false,
            |i: In| {
                Ok(Out {
                    a: i.y,
                    b: [None, None],
                    inner: Inner { c: vec![] },
                })
            },
        )
        .unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(
            lines[0].starts_with("{\"id\":1.50e0,\"a\":0.0"),
            "{}",
            lines[0]
        );
        assert!(
            lines[1].starts_with("{\"id\":\"x\\/y\",\"a\":"),
            "{}",
            lines[1]
        );
    }
}
