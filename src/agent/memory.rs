//! What a tabular rule keeps beside its table between steps (Monte Carlo control's episode
//! so far and its counts), saved with the table in a checkpoint under the rule's own key.
//!
//! Why a trait object: the table agent is one type for every rule, so that the worker and
//! checkpoints hold it alike; a rule's memory is its own type in its own file.

use std::any::Any;
use std::fmt;

use serde::Serialize;

use super::QTable;

/// A rule's memory: its key in a saved agent, and whether it fits the table it is saved with.
pub trait RuleMemory: Clone + PartialEq + Serialize + fmt::Debug + Send + Sync + 'static {
    /// The key it is saved under, beside the table.
    const KEY: &'static str;
    /// Whether it fits the table (a checkpoint read from disk might not).
    fn fits(&self, q: &QTable) -> bool;
}

/// A memory of any rule, as the table agent holds it.
pub trait MemoryObject: fmt::Debug + Send + Sync {
    fn key(&self) -> &'static str;
    fn fits(&self, q: &QTable) -> bool;
    fn clone_box(&self) -> Box<dyn MemoryObject>;
    fn same_as(&self, other: &dyn MemoryObject) -> bool;
    fn as_any(&self) -> &dyn Any;
    fn as_any_mut(&mut self) -> &mut dyn Any;
    fn to_json(&self) -> serde_json::Result<String>;
}

impl<T: RuleMemory> MemoryObject for T {
    fn key(&self) -> &'static str {
        T::KEY
    }

    fn fits(&self, q: &QTable) -> bool {
        RuleMemory::fits(self, q)
    }

    fn clone_box(&self) -> Box<dyn MemoryObject> {
        Box::new(self.clone())
    }

    fn same_as(&self, other: &dyn MemoryObject) -> bool {
        other.as_any().downcast_ref::<T>() == Some(self)
    }

    fn as_any(&self) -> &dyn Any {
        self
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }

    fn to_json(&self) -> serde_json::Result<String> {
        serde_json::to_string(self)
    }
}

/// The table agent's slot for its rule's memory.
pub struct Memory(pub Box<dyn MemoryObject>);

impl Memory {
    pub fn new<T: RuleMemory>(memory: T) -> Memory {
        Memory(Box::new(memory))
    }

    pub fn get_mut<T: 'static>(&mut self) -> Option<&mut T> {
        self.0.as_any_mut().downcast_mut()
    }

    /// Reads a memory of type `T` back from its saved value.
    pub fn load<T: RuleMemory + serde::de::DeserializeOwned>(
        value: serde_json::Value,
    ) -> serde_json::Result<Memory> {
        Ok(Memory::new(serde_json::from_value::<T>(value)?))
    }
}

impl Clone for Memory {
    fn clone(&self) -> Self {
        Memory(self.0.clone_box())
    }
}

impl PartialEq for Memory {
    fn eq(&self, other: &Self) -> bool {
        self.0.same_as(other.0.as_ref())
    }
}

impl fmt::Debug for Memory {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}
