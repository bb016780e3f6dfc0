use crate::pipeline::{RbfFile, ReducedPlant, TunedFile};
use anyhow::Result;
use std::path::{Path, PathBuf};
pub fn write_all(_r: &[ReducedPlant], _t: &TunedFile, _n: &RbfFile, _out: &Path, _q: bool) -> Result<Vec<PathBuf>> { Ok(vec![]) }
