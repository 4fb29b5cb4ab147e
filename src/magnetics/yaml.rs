//! Loader of the MSRL MPEM calibration YAML format (`ethz-msrl/Tesla_core_public`,
//! `mag_control/mpem/cal/*.yaml`), with line numbers on every error.
//!
//! Rules (reference/mpem/README.md, "Loading the YAML"): `System_Name`,
//! `Workspace_Dimensions` (3 × [min, max]) and `Coil_List` are required; each coil has a
//! `Source_List`; each source has `Source_Position` (3), `Source_Direction` (3, normalised
//! here) and exactly one non-null of `A_Coeff` / `B_Coeff` (a missing key counts as
//! non-null, as in the reference); list entry k is order k + 1. A coil whose name contains
//! `Offset` is the constant background, not a column. Initial-guess files for fitting
//! (`*_IC.yaml`: placeholder workspace `±99e99`) are rejected with a message saying so.

use super::error::CalibrationError;
use super::field_model::{Coil, FieldModel};
use super::mpem::{Family, Source, MAX_COILS};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use serde_saphyr::Spanned;
use std::fmt;
use std::path::Path;

/// A YAML node with its source line, so that every error can point at the line.
#[derive(Debug, Clone)]
enum Node {
    Null,
    Bool,
    Num(f64),
    Str(String),
    Seq(Vec<Spanned<Node>>),
    Map(Vec<(String, Spanned<Node>)>),
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Node;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a YAML value")
            }
            fn visit_unit<E: de::Error>(self) -> Result<Node, E> {
                Ok(Node::Null)
            }
            fn visit_none<E: de::Error>(self) -> Result<Node, E> {
                Ok(Node::Null)
            }
            fn visit_some<D2: Deserializer<'de>>(self, d: D2) -> Result<Node, D2::Error> {
                Node::deserialize(d)
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<Node, E> {
                let _ = v;
                Ok(Node::Bool)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Node, E> {
                Ok(Node::Num(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Node, E> {
                Ok(Node::Num(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Node, E> {
                Ok(Node::Num(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Node, E> {
                Ok(Node::Str(v.to_string()))
            }
            fn visit_string<E: de::Error>(self, v: String) -> Result<Node, E> {
                Ok(Node::Str(v))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Node, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = a.next_element::<Spanned<Node>>()? {
                    v.push(x);
                }
                Ok(Node::Seq(v))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Node, A::Error> {
                let mut v = Vec::new();
                while let Some(k) = a.next_key::<String>()? {
                    let val = a.next_value::<Spanned<Node>>()?;
                    v.push((k, val));
                }
                Ok(Node::Map(v))
            }
        }
        d.deserialize_any(V)
    }
}

fn line_of(n: &Spanned<Node>) -> Option<u64> {
    let l = n.referenced.line();
    (l > 0).then_some(l)
}

struct Ctx<'a> {
    file: &'a Path,
}

impl Ctx<'_> {
    fn err(&self, line: Option<u64>, key: &str, problem: &str, fix: &str) -> CalibrationError {
        CalibrationError::invalid(self.file, line, key, problem, fix)
    }

    fn get<'n>(
        &self,
        map: &'n [(String, Spanned<Node>)],
        map_line: Option<u64>,
        key: &str,
        path: &str,
        fix: &str,
    ) -> Result<&'n Spanned<Node>, CalibrationError> {
        map.iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v)
            .ok_or_else(|| self.err(map_line, &join(path, key), "missing required key", fix))
    }

    fn number(&self, n: &Spanned<Node>, key: &str) -> Result<f64, CalibrationError> {
        match &n.value {
            Node::Num(v) if v.is_finite() => Ok(*v),
            Node::Num(v) => Err(self.err(
                line_of(n),
                key,
                &format!("value {v} is not finite"),
                "replace it with a finite number",
            )),
            // yaml-cpp (the reference) reads numbers written in forms a YAML 1.2 core resolver
            // may leave as strings; accept them as long as they parse.
            Node::Str(s)
                if matches!(
                    s.trim().to_lowercase().as_str(),
                    ".nan" | "nan" | ".inf" | "+.inf" | "-.inf" | "inf" | "-inf"
                ) =>
            {
                Err(self.err(
                    line_of(n),
                    key,
                    &format!("value {} is not finite", s.trim()),
                    "replace it with a finite number",
                ))
            }
            Node::Str(s) => match s.trim().parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(v) => Err(self.err(
                    line_of(n),
                    key,
                    &format!("value {v} is not finite"),
                    "replace it with a finite number",
                )),
                Err(_) => Err(self.err(
                    line_of(n),
                    key,
                    &format!("expected a number, found the text {s:?}"),
                    "write a plain number such as 1.5e-06",
                )),
            },
            other => Err(self.err(
                line_of(n),
                key,
                &format!("expected a number, found {}", kind(other)),
                "write a plain number such as 1.5e-06",
            )),
        }
    }

    fn vector(
        &self,
        n: &Spanned<Node>,
        key: &str,
        len: usize,
    ) -> Result<Vec<f64>, CalibrationError> {
        let Node::Seq(items) = &n.value else {
            return Err(self.err(
                line_of(n),
                key,
                &format!("expected a list of {len} numbers, found {}", kind(&n.value)),
                &format!("write it as a YAML list of {len} numbers"),
            ));
        };
        if items.len() != len {
            return Err(self.err(
                line_of(n),
                key,
                &format!("expected {len} numbers, found {}", items.len()),
                &format!("give exactly {len} numbers"),
            ));
        }
        items
            .iter()
            .enumerate()
            .map(|(i, x)| self.number(x, &format!("{key}[{i}]")))
            .collect()
    }

    fn coeffs(&self, n: &Spanned<Node>, key: &str) -> Result<Option<Vec<f64>>, CalibrationError> {
        match &n.value {
            Node::Null => Ok(None),
            Node::Seq(items) => {
                if items.is_empty() {
                    return Err(self.err(
                        line_of(n),
                        key,
                        "empty coefficient list",
                        "give at least the order-1 coefficient, or write `~` for none",
                    ));
                }
                items
                    .iter()
                    .enumerate()
                    .map(|(i, x)| self.number(x, &format!("{key}[{i}]")))
                    .collect::<Result<Vec<_>, _>>()
                    .map(Some)
            }
            // a single number is a one-element list (order 1)
            Node::Num(_) | Node::Str(_) => Ok(Some(vec![self.number(n, key)?])),
            other => Err(self.err(
                line_of(n),
                key,
                &format!(
                    "expected a list of coefficients or `~`, found {}",
                    kind(other)
                ),
                "write a YAML list of numbers (orders 1, 2, …) or `~`",
            )),
        }
    }

    fn string_list(&self, n: &Spanned<Node>, key: &str) -> Result<Vec<String>, CalibrationError> {
        let Node::Seq(items) = &n.value else {
            return Err(self.err(
                line_of(n),
                key,
                &format!("expected a list of names, found {}", kind(&n.value)),
                "write it as a YAML list of names",
            ));
        };
        items
            .iter()
            .map(|x| match &x.value {
                Node::Str(s) => Ok(s.clone()),
                Node::Num(v) => Ok(format!("{v}")),
                other => Err(self.err(
                    line_of(x),
                    key,
                    &format!("expected a name, found {}", kind(other)),
                    "list names as plain strings",
                )),
            })
            .collect()
    }

    fn map<'n>(
        &self,
        n: &'n Spanned<Node>,
        key: &str,
    ) -> Result<&'n [(String, Spanned<Node>)], CalibrationError> {
        match &n.value {
            Node::Map(m) => Ok(m),
            other => Err(self.err(
                line_of(n),
                key,
                &format!("expected a mapping, found {}", kind(other)),
                "indent its entries as a YAML mapping",
            )),
        }
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn kind(n: &Node) -> &'static str {
    match n {
        Node::Null => "`~` (null)",
        Node::Bool => "a boolean",
        Node::Num(_) => "a number",
        Node::Str(_) => "text",
        Node::Seq(_) => "a list",
        Node::Map(_) => "a mapping",
    }
}

/// Read an MSRL MPEM calibration YAML file.
pub fn load_mpem_yaml(path: &Path) -> Result<FieldModel, CalibrationError> {
    let text = crate::bundled::read_to_string(path).map_err(|e| CalibrationError::Io {
        file: path.to_path_buf(),
        source: e,
    })?;
    parse_mpem_yaml(&text, path)
}

/// Parse MSRL MPEM calibration YAML text; `path` is used in messages only.
pub fn parse_mpem_yaml(text: &str, path: &Path) -> Result<FieldModel, CalibrationError> {
    let ctx = Ctx { file: path };
    let root: Spanned<Node> = serde_saphyr::from_str(text).map_err(|e| {
        let line = e.location().map(|l| l.line()).filter(|&l| l > 0);
        let msg = e.to_string();
        let first = msg.lines().next().unwrap_or("invalid YAML").to_string();
        CalibrationError::Syntax {
            at: super::error::FileLocation {
                file: path.to_path_buf(),
                line,
            },
            message: format!("not valid YAML: {first}"),
        }
    })?;
    let Node::Map(top) = &root.value else {
        return Err(ctx.err(
            line_of(&root),
            "(document)",
            "the document is not a mapping of calibration keys",
            "an MPEM calibration starts with keys such as `System_Name:` and `Coil_List:`",
        ));
    };
    let top_line = line_of(&root).or(Some(1));
    let name_node = ctx.get(
        top,
        top_line,
        "System_Name",
        "",
        "add `System_Name: <name>` at the top level",
    )?;
    let name = match &name_node.value {
        Node::Str(s) => s.clone(),
        Node::Num(v) => format!("{v}"),
        other => {
            return Err(ctx.err(
                line_of(name_node),
                "System_Name",
                &format!("expected a name, found {}", kind(other)),
                "write `System_Name: <name>`",
            ))
        }
    };
    let ws_node = ctx.get(
        top,
        top_line,
        "Workspace_Dimensions",
        "",
        "add `Workspace_Dimensions:` with three [min, max] pairs in metres",
    )?;
    let Node::Seq(ws_items) = &ws_node.value else {
        return Err(ctx.err(
            line_of(ws_node),
            "Workspace_Dimensions",
            &format!(
                "expected 3 [min, max] pairs, found {}",
                kind(&ws_node.value)
            ),
            "write three [min, max] pairs (x, y, z) in metres",
        ));
    };
    if ws_items.len() != 3 {
        return Err(ctx.err(
            line_of(ws_node),
            "Workspace_Dimensions",
            &format!("expected 3 [min, max] pairs, found {}", ws_items.len()),
            "write three [min, max] pairs (x, y, z) in metres",
        ));
    }
    let mut ws = [[0.0; 2]; 3];
    for (i, item) in ws_items.iter().enumerate() {
        let v = ctx.vector(item, &format!("Workspace_Dimensions[{i}]"), 2)?;
        ws[i] = [v[0], v[1]];
    }
    if ws.iter().flatten().any(|v| v.abs() > 1e6) {
        return Err(ctx.err(
            line_of(ws_node),
            "Workspace_Dimensions",
            "placeholder workspace (±99e99): this is an initial-guess file for fitting a calibration (like OctoMag_IC.yaml), not a calibration",
            "pass the calibration produced by the fit (e.g. OctoMag_Calibration.yaml), not its initial guess",
        ));
    }
    let list_node = ctx.get(
        top,
        top_line,
        "Coil_List",
        "",
        "add `Coil_List:` with the names of the coils in column order",
    )?;
    let coil_names = ctx.string_list(list_node, "Coil_List")?;
    let mut coils = Vec::new();
    let mut offset = Vec::new();
    for (ci, cname) in coil_names.iter().enumerate() {
        let cnode = top.iter().find(|(k, _)| k == cname).map(|(_, v)| v).ok_or_else(|| {
            let line = match &list_node.value {
                Node::Seq(items) => items.get(ci).and_then(line_of),
                _ => line_of(list_node),
            };
            ctx.err(
                line,
                &format!("Coil_List[{ci}]"),
                &format!("coil `{cname}` is listed in Coil_List but has no `{cname}:` section"),
                &format!("add a `{cname}:` section with its Source_List, or remove it from Coil_List"),
            )
        })?;
        let cmap = ctx.map(cnode, cname)?;
        let slist_node = ctx.get(
            cmap,
            line_of(cnode),
            "Source_List",
            cname,
            "add `Source_List:` with the names of the coil's sources",
        )?;
        let src_names = ctx.string_list(slist_node, &join(cname, "Source_List"))?;
        if src_names.is_empty() {
            return Err(ctx.err(
                line_of(slist_node),
                &join(cname, "Source_List"),
                "the coil has no sources",
                "list at least one source",
            ));
        }
        let mut sources = Vec::new();
        for (si, sname) in src_names.iter().enumerate() {
            let spath = join(cname, sname);
            let snode = cmap
                .iter()
                .find(|(k, _)| k == sname)
                .map(|(_, v)| v)
                .ok_or_else(|| {
                    let line = match &slist_node.value {
                        Node::Seq(items) => items.get(si).and_then(line_of),
                        _ => line_of(slist_node),
                    };
                    ctx.err(
                        line,
                        &format!("{cname}.Source_List[{si}]"),
                        &format!(
                            "source `{sname}` is listed but has no `{sname}:` section in `{cname}`"
                        ),
                        &format!(
                            "add `{sname}:` under `{cname}:` or remove it from the Source_List"
                        ),
                    )
                })?;
            sources.push(parse_source(&ctx, snode, &spath)?);
        }
        if cname.contains("Offset") {
            offset.extend(sources);
        } else {
            coils.push(Coil {
                name: cname.clone(),
                sources,
            });
        }
    }
    if coils.is_empty() {
        return Err(ctx.err(
            line_of(list_node),
            "Coil_List",
            "no coils (only an Offset entry or an empty list)",
            "list the coils of the system",
        ));
    }
    if coils.len() > MAX_COILS {
        return Err(ctx.err(
            line_of(list_node),
            "Coil_List",
            &format!("{} coils; emns supports at most {MAX_COILS}", coils.len()),
            "split the system or raise MAX_COILS",
        ));
    }
    Ok(FieldModel {
        name,
        coils,
        offset,
        workspace_m: Some(ws),
    })
}

fn parse_source(
    ctx: &Ctx<'_>,
    node: &Spanned<Node>,
    path: &str,
) -> Result<Source, CalibrationError> {
    let m = ctx.map(node, path)?;
    let line = line_of(node);
    let pos_node = ctx.get(
        m,
        line,
        "Source_Position",
        path,
        "add `Source_Position:` with 3 numbers (m)",
    )?;
    let pos = ctx.vector(pos_node, &join(path, "Source_Position"), 3)?;
    let dir_node = ctx.get(
        m,
        line,
        "Source_Direction",
        path,
        "add `Source_Direction:` with 3 numbers",
    )?;
    let dir = ctx.vector(dir_node, &join(path, "Source_Direction"), 3)?;
    let norm = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
    if norm < 1e-12 {
        return Err(ctx.err(
            line_of(dir_node),
            &join(path, "Source_Direction"),
            "zero direction vector (it cannot be normalised)",
            "give the source axis as a non-zero vector",
        ));
    }
    // A missing coefficient key counts as non-null, as in the reference.
    let a_node = m.iter().find(|(k, _)| k == "A_Coeff").map(|(_, v)| v);
    let b_node = m.iter().find(|(k, _)| k == "B_Coeff").map(|(_, v)| v);
    let both_fix = "write exactly one of `A_Coeff` and `B_Coeff` as a list and the other as `~`";
    let (family, coeffs) = match (a_node, b_node) {
        (Some(a), Some(b)) => {
            let ca = ctx.coeffs(a, &join(path, "A_Coeff"))?;
            let cb = ctx.coeffs(b, &join(path, "B_Coeff"))?;
            match (ca, cb) {
                (Some(c), None) => (Family::Interior, c),
                (None, Some(c)) => (Family::Exterior, c),
                (Some(_), Some(_)) => {
                    return Err(ctx.err(
                        line,
                        path,
                        "both A_Coeff and B_Coeff are defined",
                        both_fix,
                    ))
                }
                (None, None) => {
                    return Err(ctx.err(line, path, "both A_Coeff and B_Coeff are `~`", both_fix))
                }
            }
        }
        (None, _) | (_, None) => {
            let missing = if a_node.is_none() {
                "A_Coeff"
            } else {
                "B_Coeff"
            };
            return Err(ctx.err(
                line,
                &join(path, missing),
                &format!("missing key `{missing}` (the reference treats a missing key as defined, so both would be defined)"),
                both_fix,
            ));
        }
    };
    Ok(Source {
        position_m: [pos[0], pos[1], pos[2]],
        direction: [dir[0] / norm, dir[1] / norm, dir[2] / norm],
        family,
        coefficients: coeffs,
    })
}
