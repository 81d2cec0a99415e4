//! An independent decoder for ROS 2 messages as MCAP stores them: a `ros2msg` schema
//! (the main .msg text, then each dependency after a line of '=' and `MSG: pkg/Type`,
//! as rosbag2 writes it) and a CDR payload (XCDR1 / "plain" CDR, little endian, with the
//! 4-byte encapsulation header `00 01 00 00`).
//!
//! std only, written from the specs (OMG CDR as used by ROS 2 / Fast-DDS; ROS 2 .msg
//! syntax), so it shares no code with the writer under test.
//!
//! CDR rules applied: a primitive of size n (1, 2, 4, 8) is aligned to n, counted from
//! the byte after the encapsulation header; a string is a 4-aligned u32 length that
//! counts the terminating NUL, then the bytes, then the NUL; a sequence `T[]` / `T[<=N]`
//! is a 4-aligned u32 element count then the elements; a fixed array `T[N]` is just N
//! elements; a nested message is its fields in order with no padding of its own; a
//! message with no fields is one dummy byte (rosidl's `structure_needs_at_least_one_member`).
//! Constants and default values are parsed but not on the wire.
//!
//! ```ignore
//! let d = ros2msg::decode("sensor_msgs/msg/LaserScan", schema_text, payload)?;
//! assert!(d.exact());                       // every byte consumed, no stray bytes
//! assert_eq!(d.value["header"]["frame_id"].as_str(), Some("laser"));
//! assert_eq!(d.value.get("ranges[1]").and_then(|v| v.as_f64()), Some(f64::INFINITY));
//! ```
#![allow(dead_code)]

use std::collections::HashMap;
use std::fmt;

/// A decoded value. Messages keep their fields in definition order.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Bool(bool),
    I8(i8),
    U8(u8),
    I16(i16),
    U16(u16),
    I32(i32),
    U32(u32),
    I64(i64),
    U64(u64),
    F32(f32),
    F64(f64),
    String(String),
    Array(Vec<Value>),
    Message(Vec<(String, Value)>),
}

impl Value {
    /// A field of a message.
    pub fn field(&self, name: &str) -> Option<&Value> {
        match self {
            Value::Message(f) => f.iter().find(|(n, _)| n == name).map(|(_, v)| v),
            _ => None,
        }
    }
    /// A path such as `transforms[1].transform.translation.x` or `ranges[0]`.
    pub fn get(&self, path: &str) -> Option<&Value> {
        let mut v = self;
        for seg in path.split('.') {
            let (name, mut idx) = match seg.find('[') {
                Some(i) => (&seg[..i], &seg[i..]),
                None => (seg, ""),
            };
            if !name.is_empty() {
                v = v.field(name)?;
            }
            while let Some(rest) = idx.strip_prefix('[') {
                let end = rest.find(']')?;
                v = v
                    .as_array()?
                    .get(rest[..end].trim().parse::<usize>().ok()?)?;
                idx = &rest[end + 1..];
            }
        }
        Some(v)
    }
    /// Any numeric value as f64 (integers converted).
    pub fn as_f64(&self) -> Option<f64> {
        Some(match *self {
            Value::F64(x) => x,
            Value::F32(x) => x as f64,
            _ => return self.as_i128().map(|i| i as f64),
        })
    }
    fn as_i128(&self) -> Option<i128> {
        Some(match *self {
            Value::I8(x) => x as i128,
            Value::U8(x) => x as i128,
            Value::I16(x) => x as i128,
            Value::U16(x) => x as i128,
            Value::I32(x) => x as i128,
            Value::U32(x) => x as i128,
            Value::I64(x) => x as i128,
            Value::U64(x) => x as i128,
            _ => return None,
        })
    }
    /// Any integer value that fits in i64.
    pub fn as_i64(&self) -> Option<i64> {
        self.as_i128().and_then(|i| i64::try_from(i).ok())
    }
    /// Any non-negative integer value.
    pub fn as_u64(&self) -> Option<u64> {
        self.as_i128().and_then(|i| u64::try_from(i).ok())
    }
    pub fn as_bool(&self) -> Option<bool> {
        match *self {
            Value::Bool(b) => Some(b),
            _ => None,
        }
    }
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::String(s) => Some(s),
            _ => None,
        }
    }
    pub fn as_array(&self) -> Option<&[Value]> {
        match self {
            Value::Array(a) => Some(a),
            _ => None,
        }
    }
    /// A numeric array as Vec<f64>.
    pub fn f64s(&self) -> Option<Vec<f64>> {
        self.as_array()?.iter().map(Value::as_f64).collect()
    }
    /// An integer array as Vec<i64>.
    pub fn i64s(&self) -> Option<Vec<i64>> {
        self.as_array()?.iter().map(Value::as_i64).collect()
    }
    /// Field names of a message, in order.
    pub fn names(&self) -> Vec<&str> {
        match self {
            Value::Message(f) => f.iter().map(|(n, _)| n.as_str()).collect(),
            _ => Vec::new(),
        }
    }
}

impl std::ops::Index<&str> for Value {
    type Output = Value;
    fn index(&self, name: &str) -> &Value {
        self.get(name)
            .unwrap_or_else(|| panic!("no `{name}` in value with fields {:?}", self.names()))
    }
}
impl std::ops::Index<usize> for Value {
    type Output = Value;
    fn index(&self, i: usize) -> &Value {
        &self.as_array().expect("not an array")[i]
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Error(pub String);
impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Error {}
fn err<T>(msg: impl Into<String>) -> Result<T, Error> {
    Err(Error(msg.into()))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prim {
    Bool,
    Byte,
    Char,
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
    /// `string` or `string<=N`.
    String(Option<usize>),
}
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Base {
    Prim(Prim),
    /// Resolved to `pkg/Name`.
    Msg(String),
}
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arity {
    One,
    /// `T[N]`
    Fixed(usize),
    /// `T[]` (None) or `T[<=N]`.
    Seq(Option<usize>),
}
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    pub name: String,
    pub base: Base,
    pub arity: Arity,
    /// `float64 w 1` gives Some("1"); not on the wire.
    pub default: Option<String>,
}
#[derive(Clone, Debug, PartialEq)]
pub struct Constant {
    pub ty: String,
    pub name: String,
    /// Raw text; a string constant's quotes are removed.
    pub value: String,
}
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MsgDef {
    pub fields: Vec<Field>,
    pub constants: Vec<Constant>,
}

/// A parsed schema: the root type and every definition, keyed `pkg/Name`.
#[derive(Clone, Debug)]
pub struct Schema {
    pub root: String,
    pub defs: HashMap<String, MsgDef>,
}

/// `pkg/msg/Name` or `pkg/Name` -> `pkg/Name`.
pub fn normalize(name: &str) -> Result<String, Error> {
    let p: Vec<&str> = name.trim().split('/').collect();
    match p[..] {
        [pkg, "msg", n] | [pkg, n] if !pkg.is_empty() && !n.is_empty() => Ok(format!("{pkg}/{n}")),
        _ => err(format!(
            "bad type name `{name}` (want pkg/msg/Name or pkg/Name)"
        )),
    }
}

fn is_ident(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_alphabetic())
        && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
}

/// Removes a `#` comment that is not inside quotes.
fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    for (i, ch) in line.char_indices() {
        match (quote, ch) {
            (None, '#') => return &line[..i],
            (None, '"' | '\'') => quote = Some(ch),
            (Some(q), c) if c == q => quote = None,
            _ => {}
        }
    }
    line
}

fn parse_prim(t: &str) -> Result<Option<Prim>, Error> {
    use Prim::*;
    Ok(Some(match t {
        "bool" => Bool,
        "byte" => Byte,
        "char" => Char,
        "int8" => I8,
        "uint8" => U8,
        "int16" => I16,
        "uint16" => U16,
        "int32" => I32,
        "uint32" => U32,
        "int64" => I64,
        "uint64" => U64,
        "float32" => F32,
        "float64" => F64,
        "string" => String(None),
        _ if t.starts_with("string<=") => match t[8..].parse() {
            Ok(n) => String(Some(n)),
            Err(_) => return err(format!("bad bounded string `{t}`")),
        },
        _ if t == "wstring" || t.starts_with("wstring<=") => {
            return err("wstring is not supported")
        }
        _ => return Ok(None),
    }))
}

fn parse_def(pkg: &str, text: &str) -> Result<MsgDef, Error> {
    let mut def = MsgDef::default();
    for (ln, raw) in text.lines().enumerate() {
        let line = strip_comment(raw).trim();
        if line.is_empty() {
            continue;
        }
        let bad = |m: &str| Error(format!("line {} `{}`: {m}", ln + 1, raw.trim()));
        let (ty, rest) = line
            .split_once(char::is_whitespace)
            .ok_or_else(|| bad("no field name"))?;
        let rest = rest.trim();
        if let Some((name, value)) = rest.split_once('=').filter(|(n, _)| is_ident(n.trim())) {
            let v = value.trim();
            let unq = v.len() >= 2
                && (v.starts_with('"') && v.ends_with('"')
                    || v.starts_with('\'') && v.ends_with('\''));
            let value = if ty.starts_with("string") && unq {
                &v[1..v.len() - 1]
            } else {
                v
            };
            def.constants.push(Constant {
                ty: ty.into(),
                name: name.trim().into(),
                value: value.into(),
            });
            continue;
        }
        let (name, default) = match rest.split_once(char::is_whitespace) {
            Some((n, d)) => (n, Some(d.trim().to_string())),
            None => (rest, None),
        };
        if !is_ident(name) {
            return Err(bad("bad field name"));
        }
        let (bt, arity) = match ty.find('[') {
            None => (ty, Arity::One),
            Some(i) => {
                let inner = ty[i + 1..]
                    .strip_suffix(']')
                    .ok_or_else(|| bad("bad array type"))?
                    .trim();
                let arity = if inner.is_empty() {
                    Arity::Seq(None)
                } else if let Some(b) = inner.strip_prefix("<=") {
                    Arity::Seq(Some(b.trim().parse().map_err(|_| bad("bad bound"))?))
                } else {
                    Arity::Fixed(inner.parse().map_err(|_| bad("bad array size"))?)
                };
                (&ty[..i], arity)
            }
        };
        let base = match parse_prim(bt).map_err(|e| bad(&e.0))? {
            Some(p) => Base::Prim(p),
            None if bt.contains('/') => Base::Msg(normalize(bt).map_err(|e| bad(&e.0))?),
            // Relative to this package; resolved (with the `Header` special case) later.
            None if is_ident(bt) => Base::Msg(format!("{pkg}/{bt}")),
            None => return Err(bad("bad type")),
        };
        def.fields.push(Field {
            name: name.into(),
            base,
            arity,
            default,
        });
    }
    Ok(def)
}

/// Parses a `ros2msg` schema for the type `name` (`pkg/msg/Name` or `pkg/Name`).
pub fn parse(name: &str, text: &str) -> Result<Schema, Error> {
    let root = normalize(name)?;
    let mut sections: Vec<(String, String)> = vec![(root.clone(), String::new())];
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        let t = line.trim();
        if t.len() >= 3 && t.bytes().all(|b| b == b'=') {
            let head = lines
                .by_ref()
                .map(str::trim)
                .find(|l| !l.is_empty())
                .unwrap_or("");
            match head.strip_prefix("MSG:") {
                Some(n) => sections.push((normalize(n)?, String::new())),
                None => {
                    return err(format!(
                        "after a '=' line expected `MSG: pkg/Type`, got `{head}`"
                    ))
                }
            }
        } else {
            let s = &mut sections.last_mut().unwrap().1;
            s.push_str(line);
            s.push('\n');
        }
    }
    let mut defs = HashMap::new();
    for (n, body) in &sections {
        let pkg = n.split('/').next().unwrap();
        let def = parse_def(pkg, body).map_err(|e| Error(format!("{n}: {}", e.0)))?;
        if defs.insert(n.clone(), def).is_some() {
            return err(format!("{n} defined twice"));
        }
    }
    // Bare `Header` means std_msgs/Header unless the package has its own; check every reference.
    let names: Vec<String> = defs.keys().cloned().collect();
    for (n, def) in defs.iter_mut() {
        for f in &mut def.fields {
            if let Base::Msg(t) = &mut f.base {
                let bare_header = *t == format!("{}/Header", n.split('/').next().unwrap());
                if !names.contains(t) && bare_header && names.iter().any(|x| x == "std_msgs/Header")
                {
                    *t = "std_msgs/Header".into();
                }
                if !names.contains(t) {
                    return err(format!(
                        "{n}.{}: type {t} is not defined in the schema",
                        f.name
                    ));
                }
            }
        }
    }
    Ok(Schema { root, defs })
}

/// The result of decoding one payload.
#[derive(Clone, Debug)]
pub struct Decoded {
    pub value: Value,
    /// Bytes read, including the 4-byte encapsulation header.
    pub consumed: usize,
    /// Bytes left after the message (minus any the header's options declare as padding).
    pub trailing: usize,
    /// Padding bytes that were not zero (CDR leaves them unspecified; a sign of a
    /// misaligned writer when the other side writes zeros).
    pub nonzero_padding: usize,
    /// Encapsulation options (bytes 2 and 3 of the header).
    pub options: [u8; 2],
}
impl Decoded {
    /// The payload was consumed exactly.
    pub fn exact(&self) -> bool {
        self.trailing == 0
    }
}

struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    nonzero_padding: usize,
}
impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], Error> {
        if self.buf.len() - self.pos < n {
            return err(format!(
                ": needs {n} bytes at offset {}, only {} left",
                self.pos,
                self.buf.len() - self.pos
            ));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn align(&mut self, n: usize) -> Result<(), Error> {
        let pad = (n - self.pos % n) % n;
        let p = self.take(pad)?;
        self.nonzero_padding += p.iter().filter(|&&b| b != 0).count();
        Ok(())
    }
    fn fixed<const N: usize>(&mut self) -> Result<[u8; N], Error> {
        self.align(N)?;
        Ok(self.take(N)?.try_into().unwrap())
    }
    fn u32(&mut self) -> Result<u32, Error> {
        self.fixed::<4>().map(u32::from_le_bytes)
    }
}

/// Prefixes a decode error (whose leaf message starts with ": ") with a path segment.
fn ctx(e: Error, what: &str) -> Error {
    let sep = if e.0.starts_with('[') || e.0.starts_with(':') {
        ""
    } else {
        "."
    };
    Error(format!("{what}{sep}{}", e.0))
}

impl Schema {
    pub fn root_def(&self) -> &MsgDef {
        &self.defs[&self.root]
    }
    /// Constants of a type (`pkg/msg/Name` or `pkg/Name`).
    pub fn constants(&self, ty: &str) -> Vec<Constant> {
        normalize(ty)
            .ok()
            .and_then(|t| self.defs.get(&t))
            .map(|d| d.constants.clone())
            .unwrap_or_default()
    }

    /// Decodes a payload (with its encapsulation header).
    pub fn decode(&self, payload: &[u8]) -> Result<Decoded, Error> {
        if payload.len() < 4 {
            return err("payload shorter than the 4-byte encapsulation header");
        }
        if payload[..2] != [0x00, 0x01] {
            return err(format!(
                "encapsulation {:02x} {:02x} is not CDR_LE (00 01)",
                payload[0], payload[1]
            ));
        }
        let mut r = Reader {
            buf: &payload[4..],
            pos: 0,
            nonzero_padding: 0,
        };
        let value = self
            .message(&self.root, &mut r, 0)
            .map_err(|e| Error(format!("{}: {}", self.root, e.0.trim_start_matches(": "))))?;
        let declared_pad = (payload[3] & 3) as usize;
        let left = r.buf.len() - r.pos;
        Ok(Decoded {
            value,
            consumed: 4 + r.pos,
            trailing: left.saturating_sub(declared_pad),
            nonzero_padding: r.nonzero_padding,
            options: [payload[2], payload[3]],
        })
    }

    fn message(&self, ty: &str, r: &mut Reader, depth: usize) -> Result<Value, Error> {
        if depth > 64 {
            return err(": nesting deeper than 64 (recursive schema?)");
        }
        let def = &self.defs[ty];
        if def.fields.is_empty() {
            r.take(1)?; // rosidl's dummy member of an empty message
            return Ok(Value::Message(Vec::new()));
        }
        let mut out = Vec::with_capacity(def.fields.len());
        for f in &def.fields {
            let v = self.field(f, r, depth).map_err(|e| ctx(e, &f.name))?;
            out.push((f.name.clone(), v));
        }
        Ok(Value::Message(out))
    }

    fn field(&self, f: &Field, r: &mut Reader, depth: usize) -> Result<Value, Error> {
        let n = match f.arity {
            Arity::One => return self.one(&f.base, r, depth),
            Arity::Fixed(n) => n,
            Arity::Seq(bound) => {
                let n = r.u32()? as usize;
                if bound.is_some_and(|b| n > b) {
                    return err(format!(
                        ": sequence of {n} exceeds its bound {}",
                        bound.unwrap()
                    ));
                }
                // Every element takes at least one byte, so this rejects garbage lengths early.
                if n > r.buf.len() - r.pos {
                    return err(format!(
                        ": sequence length {n} exceeds the {} bytes left",
                        r.buf.len() - r.pos
                    ));
                }
                n
            }
        };
        let mut items = Vec::with_capacity(n);
        for i in 0..n {
            items.push(
                self.one(&f.base, r, depth)
                    .map_err(|e| ctx(e, &format!("[{i}]")))?,
            );
        }
        Ok(Value::Array(items))
    }

    fn one(&self, base: &Base, r: &mut Reader, depth: usize) -> Result<Value, Error> {
        let p = match base {
            Base::Msg(t) => return self.message(t, r, depth + 1),
            Base::Prim(p) => *p,
        };
        Ok(match p {
            Prim::Bool => match r.take(1)?[0] {
                0 => Value::Bool(false),
                1 => Value::Bool(true),
                b => return err(format!(": bool byte {b} at offset {}", r.pos - 1)),
            },
            Prim::Byte | Prim::Char | Prim::U8 => Value::U8(r.take(1)?[0]),
            Prim::I8 => Value::I8(r.take(1)?[0] as i8),
            Prim::I16 => Value::I16(i16::from_le_bytes(r.fixed()?)),
            Prim::U16 => Value::U16(u16::from_le_bytes(r.fixed()?)),
            Prim::I32 => Value::I32(i32::from_le_bytes(r.fixed()?)),
            Prim::U32 => Value::U32(u32::from_le_bytes(r.fixed()?)),
            Prim::I64 => Value::I64(i64::from_le_bytes(r.fixed()?)),
            Prim::U64 => Value::U64(u64::from_le_bytes(r.fixed()?)),
            Prim::F32 => Value::F32(f32::from_le_bytes(r.fixed()?)),
            Prim::F64 => Value::F64(f64::from_le_bytes(r.fixed()?)),
            Prim::String(bound) => {
                let at = r.pos;
                let len = r.u32()? as usize;
                if len == 0 {
                    // Not what rosidl writers produce (they write 1 and a NUL) but readers accept it.
                    return Ok(Value::String(String::new()));
                }
                let b = r.take(len)?;
                let (body, nul) = b.split_at(len - 1);
                if nul != [0] || body.contains(&0) {
                    return err(format!(
                        ": string at offset {at} (length {len}) is not exactly NUL-terminated"
                    ));
                }
                if bound.is_some_and(|m| body.len() > m) {
                    return err(format!(
                        ": string of {} bytes exceeds its bound {}",
                        body.len(),
                        bound.unwrap()
                    ));
                }
                match std::str::from_utf8(body) {
                    Ok(s) => Value::String(s.to_string()),
                    Err(e) => return err(format!(": string at offset {at} is not UTF-8: {e}")),
                }
            }
        })
    }
}

/// Parses the schema and decodes one payload.
pub fn decode(type_name: &str, schema_text: &str, payload: &[u8]) -> Result<Decoded, Error> {
    parse(type_name, schema_text)?.decode(payload)
}

/// Like [`decode`], but also fails unless the payload was consumed exactly and all
/// padding was zero.
pub fn decode_exact(type_name: &str, schema_text: &str, payload: &[u8]) -> Result<Value, Error> {
    let d = decode(type_name, schema_text, payload)?;
    if !d.exact() {
        return err(format!(
            "{type_name}: {} trailing bytes after {} consumed",
            d.trailing, d.consumed
        ));
    }
    if d.nonzero_padding != 0 {
        return err(format!(
            "{type_name}: {} padding bytes are not zero",
            d.nonzero_padding
        ));
    }
    Ok(d.value)
}

/// The number at `path` in `v` (a test's shorthand: panics, naming the path, if absent).
pub fn f(v: &Value, path: &str) -> f64 {
    v.get(path)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("no number at {path}"))
}

/// The string at `path` in `v`, as [`f`].
pub fn s<'a>(v: &'a Value, path: &str) -> &'a str {
    v.get(path)
        .and_then(Value::as_str)
        .unwrap_or_else(|| panic!("no string at {path}"))
}
