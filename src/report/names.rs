//! File names of a scene's outputs: one per run that has a table, unique within the set, saying
//! what it holds (study, model with its options, the swept value as a short decimal).

use std::collections::HashSet;

use crate::scene::{RunRecord, Scene, Study};

/// A number in a file name: at most 12 significant digits, no trailing zeros, plain decimal
/// between 1e-4 and 1e6 and exponent form outside ("0.3", not "0.30000000000000004").
pub(crate) fn short_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = format!("{v:.11e}");
    let (mantissa, exponent) = e.split_once('e').unwrap_or((&e, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let mantissa = if mantissa.contains('.') {
        mantissa.trim_end_matches('0').trim_end_matches('.')
    } else {
        mantissa
    };
    if (-4..6).contains(&exponent) {
        // Back through f64 at that precision: the shortest form of the rounded value.
        let rounded: f64 = format!("{mantissa}e{exponent}").parse().unwrap_or(v);
        format!("{rounded}")
    } else {
        format!("{mantissa}e{exponent}")
    }
}

/// File names handed out one run at a time (as the runs stream in), each unique among those
/// handed out before and the names reserved: what [`csv_names`] gives for the whole list.
#[derive(Debug, Default)]
pub(crate) struct CsvNames {
    taken: HashSet<String>,
}

impl CsvNames {
    /// A name `base.csv`, or `base_2.csv`, `base_3.csv`, … where taken.
    pub(crate) fn unique(&mut self, base: &str) -> String {
        let mut name = format!("{base}.csv");
        let mut k = 2;
        while !self.taken.insert(name.clone()) {
            name = format!("{base}_{k}.csv");
            k += 1;
        }
        name
    }

    /// The CSV file name of `record`, if it has a table.
    pub(crate) fn next(&mut self, scene: &Scene, record: &RunRecord) -> Option<String> {
        let base = csv_base(scene, record)?;
        Some(self.unique(&base))
    }
}

/// The base name (without `.csv`) of the one table of pull-off study `index`: `pulloff`, or
/// `pulloff<index>` when the scene has several pull-off studies.
pub(crate) fn pulloff_table_base(scene: &Scene, index: usize) -> String {
    let same_kind = scene
        .studies
        .iter()
        .filter(|s| matches!(s, Study::Pulloff { .. }))
        .count();
    if same_kind > 1 {
        format!("pulloff{index}")
    } else {
        "pulloff".to_string()
    }
}

fn csv_base(scene: &Scene, r: &RunRecord) -> Option<String> {
    let study = &scene.studies[r.study?];
    let index = r.study?;
    if matches!(study, Study::Pulloff { .. } | Study::ForceCurve { .. }) {
        return None;
    }
    let same_kind = scene
        .studies
        .iter()
        .filter(|s| s.name() == study.name())
        .count();
    let kind = match study {
        Study::Path { .. } => "path",
        Study::Profile { .. } => "profile",
        Study::PulloffLocus { .. } => "locus",
        Study::Fit(_) => "fit",
        Study::Pulloff { .. } | Study::ForceCurve { .. } => return None,
    };
    let ok = match &r.result {
        Ok(crate::scene::RunData::Trace(run)) => !run.points.is_empty(),
        Ok(_) => true,
        Err(_) => false,
    };
    if !ok {
        return None;
    }
    let mut base = if same_kind > 1 {
        format!("{kind}{index}")
    } else {
        kind.to_string()
    };
    base.push('_');
    base.push_str(&scene.models[r.model].tag());
    match (study, r.relative_humidity) {
        (Study::PulloffLocus { sweep, .. }, _) => {
            base.push('_');
            base.push_str(sweep.name());
        }
        (_, Some(rh)) => {
            base.push_str("_rh");
            base.push_str(&short_number(rh));
        }
        _ => {}
    }
    Some(base)
}

/// The base name (without `.csv`) of a force-curve run's CSV under the spring `stiffness`:
/// `force_curve_<model>_rh<RH>_k<k>` (`force_curve<index>_…` when the scene has several).
pub(crate) fn force_curve_base(scene: &Scene, r: &RunRecord, stiffness: f64) -> Option<String> {
    let index = r.study?;
    let same_kind = scene
        .studies
        .iter()
        .filter(|s| matches!(s, Study::ForceCurve { .. }))
        .count();
    let mut base = if same_kind > 1 {
        format!("force_curve{index}_")
    } else {
        "force_curve_".to_string()
    };
    base.push_str(&scene.models[r.model].tag());
    if let Some(rh) = r.relative_humidity {
        base.push_str("_rh");
        base.push_str(&short_number(rh));
    }
    base.push_str("_k");
    base.push_str(&short_number(stiffness));
    Some(base)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_distinct() {
        assert_eq!(short_number(0.30000000000000004), "0.3");
        assert_eq!(short_number(0.05), "0.05");
        assert_eq!(short_number(1e-300), "1e-300");
        assert_eq!(short_number(0.9999999999999999), "1");
        assert_eq!(short_number(0.123456789012345), "0.123456789012");
        assert_eq!(short_number(2.5e7), "2.5e7");
    }
}
