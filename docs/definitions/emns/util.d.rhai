module "emns/util";

//! Small helpers shared by the stdlib modules.

/// `opts[key]` if present, else `fallback`.
/// ```rhai
/// import "emns/util" as util;
/// let t = util::get(#{ a: 1 }, "b", 2.0);   // 2.0
/// ```
fn get(opts: ?, key: ?, fallback: ?) -> ?;
