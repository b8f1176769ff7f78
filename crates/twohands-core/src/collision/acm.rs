//! The allowed-collision matrix: which body pairs are never checked.
//!
//! As MoveIt's setup assistant does: pairs of adjacent links, pairs that collide in (almost)
//! every random configuration, and pairs that collide in none are disabled. Pairs may also come
//! from an SRDF's `disable_collisions`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::robot_model::{Anchor, CollisionBody};
use crate::model::Robot;
use crate::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum DisableReason {
    Adjacent,
    Always,
    Never,
    /// Both bodies are static: nothing can change between them.
    Static,
    /// From the user (an SRDF or the API).
    User,
}

/// Disabled pairs by body names (sorted pair), with why.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(into = "AllowedCollisionsRepr", from = "AllowedCollisionsRepr")]
pub struct AllowedCollisions {
    pub pairs: BTreeMap<(String, String), DisableReason>,
    pub samples: usize,
    pub seed: u64,
}

/// JSON form: a list of pairs, since JSON keys must be strings.
#[derive(Serialize, Deserialize)]
struct AllowedCollisionsRepr {
    pairs: Vec<(String, String, DisableReason)>,
    samples: usize,
    seed: u64,
}

impl From<AllowedCollisions> for AllowedCollisionsRepr {
    fn from(acm: AllowedCollisions) -> Self {
        Self { pairs: acm.pairs.into_iter().map(|((a, b), r)| (a, b, r)).collect(), samples: acm.samples, seed: acm.seed }
    }
}

impl From<AllowedCollisionsRepr> for AllowedCollisions {
    fn from(repr: AllowedCollisionsRepr) -> Self {
        Self { pairs: repr.pairs.into_iter().map(|(a, b, r)| ((a, b), r)).collect(), samples: repr.samples, seed: repr.seed }
    }
}

impl AllowedCollisions {
    pub fn key(a: &str, b: &str) -> (String, String) {
        if a <= b {
            (a.to_string(), b.to_string())
        } else {
            (b.to_string(), a.to_string())
        }
    }

    pub fn is_disabled(&self, a: &str, b: &str) -> bool {
        self.pairs.contains_key(&Self::key(a, b))
    }

    pub fn disable(&mut self, a: &str, b: &str, reason: DisableReason) {
        self.pairs.entry(Self::key(a, b)).or_insert(reason);
    }

    pub fn count(&self, reason: DisableReason) -> usize {
        self.pairs.values().filter(|r| **r == reason).count()
    }
}

/// Pairs of bodies whose links are joined directly, or through links without collision geometry.
pub fn adjacent_pairs(robot: &Robot, bodies: &[CollisionBody]) -> Vec<(usize, usize)> {
    let model = &robot.model;
    let body_of_link: BTreeMap<usize, usize> = bodies.iter().enumerate().map(|(i, b)| (b.link, i)).collect();
    let mut pairs = Vec::new();
    for (index, body) in bodies.iter().enumerate() {
        let mut current = body.link;
        while let Some(joint) = model.links[current].parent_joint {
            current = model.joints[joint].parent_link;
            if let Some(&parent_body) = body_of_link.get(&current) {
                pairs.push((parent_body, index));
                break;
            }
        }
    }
    pairs
}

/// The static pairs and adjacency, before sampling.
pub fn structural(robot: &Robot, bodies: &[CollisionBody]) -> AllowedCollisions {
    let mut acm = AllowedCollisions::default();
    for (a, b) in adjacent_pairs(robot, bodies) {
        acm.disable(&bodies[a].name, &bodies[b].name, DisableReason::Adjacent);
    }
    for (i, a) in bodies.iter().enumerate() {
        for b in &bodies[i + 1..] {
            if a.anchor == Anchor::Static && b.anchor == Anchor::Static {
                acm.disable(&a.name, &b.name, DisableReason::Static);
            }
        }
    }
    acm
}

/// The pairs of the `<disable_collisions link1="a" link2="b" .../>` elements of an SRDF, in order.
/// Malformed XML, a root other than `<robot>`, or an element without both links is an error
/// that says where.
pub fn srdf_disabled_pairs(text: &str) -> Result<Vec<(String, String)>> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let bad = |position: u64, message: String| Error::invalid("srdf", format!("{message} (at byte {position})"));
    let (mut pairs, mut depth) = (Vec::new(), 0usize);
    loop {
        let event = reader.read_event().map_err(|error| bad(reader.error_position(), format!("malformed XML: {error}")))?;
        let element = match &event {
            Event::Start(element) | Event::Empty(element) => element,
            Event::End(_) => {
                depth -= 1;
                continue;
            }
            Event::Eof if depth > 0 => return Err(bad(reader.buffer_position(), "ends inside an element".into())),
            Event::Eof => break,
            _ => continue,
        };
        let name = String::from_utf8_lossy(element.name().as_ref()).into_owned();
        if depth == 0 && name != "robot" {
            return Err(bad(reader.buffer_position(), format!("the root element is <{name}>, not <robot>")));
        }
        if matches!(event, Event::Start(_)) {
            depth += 1;
        }
        if name == "disable_collisions" {
            let mut links = [None, None];
            for attribute in element.attributes() {
                let attribute = attribute.map_err(|error| bad(reader.buffer_position(), format!("malformed attribute: {error}")))?;
                let slot = match attribute.key.as_ref() {
                    b"link1" => 0,
                    b"link2" => 1,
                    _ => continue,
                };
                let value = attribute.unescape_value().map_err(|error| bad(reader.buffer_position(), format!("malformed attribute: {error}")))?;
                links[slot] = Some(value.into_owned());
            }
            match links {
                [Some(a), Some(b)] => pairs.push((a, b)),
                _ => return Err(bad(reader.buffer_position(), format!("<disable_collisions> number {} needs both link1 and link2", pairs.len() + 1))),
            }
        }
    }
    Ok(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srdf_pairs() {
        let text = r#"<robot name="r"><disable_collisions link1="a" link2="b" reason="Adjacent"/>
            <disable_collisions link2='d' link1='c' reason="Never" /></robot>"#;
        assert_eq!(srdf_disabled_pairs(text).unwrap(), vec![("a".into(), "b".into()), ("c".into(), "d".into())]);
    }

    #[test]
    fn malformed_srdfs_say_what_is_wrong() {
        for (text, fragment) in [
            (r#"<robot name="x"><disable_collisions link1="a""#, "malformed XML"),
            (r#"<robot name="x"><disable_collisions link1="a" link2="b"/>"#, "ends inside an element"),
            (r#"<robot name="x"><disable_collisions link1="a"/></robot>"#, "number 1 needs both link1 and link2"),
            (r#"<urdf><disable_collisions link1="a" link2="b"/></urdf>"#, "not <robot>"),
            (r#"<robot><group></robot>"#, "malformed XML"),
        ] {
            let error = srdf_disabled_pairs(text).unwrap_err().to_string();
            assert!(error.contains("srdf") && error.contains(fragment), "{text}: {error}");
        }
    }
}
