//! What a config key holds: the vocabulary of the one key table (`config::schema`) that the
//! checks, the suggestions and the docs are made from. A leaf, so that an agent's file can
//! list its own section's keys beside the section.

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KeyType {
    Float,
    Int,
    Bool,
    Str,
    FloatList,
    /// One integer or a list of them.
    Counts,
    /// A number, or a table of schedule keys.
    Schedule,
    /// A number, or `{ kind = "uniform", low, high }` (`agent.q_init`).
    QInit,
    /// Any table (checked by the environment itself).
    AnyTable,
    /// A list of `{ episode, key, value }` tables.
    Changes,
    /// `"max"`, a positive number, or `"<n>steps"`.
    Pace,
    /// One number for every dimension, or a list of one per dimension.
    Floats,
    Choice(&'static [&'static str]),
}
