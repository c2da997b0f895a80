//! The studies of the paper job as values, and their results keyed by study
//! and case.
//!
//! A [`Study`] is a name and a list of [`Case`]s (each case carries its
//! configuration, model order, λ, ρ, disturbance and operating point). The
//! job plans its studies, runs every distinct case once and hands the report
//! a [`Runs`]: the runs of each study, found by the study's [`StudyId`] and
//! by each case's [`Case::key`], never by position.

use std::collections::{BTreeMap, HashMap};

use crate::{Result, StudyError};

use super::exec::CaseRuns;
use super::setup::{Case, Config, Disturbance, Operating, Pair, TABLE_I};

/// Which study a group of cases belongs to (report order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StudyId {
    /// Table I's pairs in both configurations.
    TableI,
    /// Table I's λ = 0.995 penalties at case V's forgetting factor.
    Sensitivity,
    /// ARX(3,4,1) on two pairs of Table I.
    Order4,
    /// The best pair at the far operating point.
    FarPoint,
    /// The best pair under the load changes and the torque ramp.
    Harder,
}

/// A study: a name and its cases.
#[derive(Debug, Clone)]
pub struct Study {
    /// Which study.
    pub id: StudyId,
    /// What it compares (for messages).
    pub name: &'static str,
    /// Its cases, in report order.
    pub cases: Vec<Case>,
}

/// The Table I pair named `case` (`"I"` … `"V"`).
///
/// # Panics
///
/// If Table I has no such case (the names are constants of this module).
pub fn pair(case: &str) -> &'static Pair {
    TABLE_I
        .iter()
        .find(|p| p.case == case)
        .unwrap_or_else(|| panic!("Table I has no case {case}"))
}

/// The pair the seed ranks best (the one the studies beyond Table I use).
pub fn best_pair() -> &'static Pair {
    TABLE_I
        .iter()
        .min_by_key(|p| p.seed_rank)
        .unwrap_or(&TABLE_I[0])
}

/// The pairs the order-4 study runs: the seed's best, and the same penalty at
/// the other forgetting factor.
pub const ORDER4_PAIRS: [&str; 2] = ["III", "V"];

/// The disturbances of the harder-disturbance study.
pub const HARDER: [Disturbance; 3] = [
    Disturbance::ResistanceUp,
    Disturbance::ResistanceDown,
    Disturbance::TorqueRamp,
];

/// Table I: every pair in every configuration.
pub fn table_i() -> Study {
    Study {
        id: StudyId::TableI,
        name: "Table I",
        cases: Config::ALL
            .iter()
            .flat_map(|&c| TABLE_I.iter().map(move |p| Case::table1(c, p)))
            .collect(),
    }
}

/// The penalties of Table I's other forgetting factor run at case V's λ
/// (closest configuration), in increasing ρ; case V itself is in Table I.
pub fn sensitivity() -> Study {
    let v = pair("V");
    let mut rhos: Vec<f64> = TABLE_I
        .iter()
        .filter(|p| p.lambda != v.lambda && p.rho != v.rho)
        .map(|p| p.rho)
        .collect();
    rhos.sort_by(f64::total_cmp);
    rhos.dedup();
    Study {
        id: StudyId::Sensitivity,
        name: "the penalties at λ of case V",
        cases: rhos
            .into_iter()
            .map(|rho| Case {
                lambda: v.lambda,
                rho,
                ..Case::table1(Config::Closest, best_pair())
            })
            .collect(),
    }
}

/// ARX(3,4,1) on [`ORDER4_PAIRS`] in both configurations.
pub fn order4() -> Study {
    Study {
        id: StudyId::Order4,
        name: "order 4",
        cases: Config::ALL
            .iter()
            .flat_map(|&c| {
                ORDER4_PAIRS.map(|name| Case {
                    na: 3,
                    nb: 4,
                    ..Case::table1(c, pair(name))
                })
            })
            .collect(),
    }
}

/// The best pair at the operating point `far`, both configurations.
pub fn far_point(far: Operating) -> Study {
    Study {
        id: StudyId::FarPoint,
        name: "the far operating point",
        cases: Config::ALL
            .iter()
            .map(|&c| Case {
                operating: far,
                ..Case::table1(c, best_pair())
            })
            .collect(),
    }
}

/// The best pair under each of [`HARDER`], both configurations.
pub fn harder() -> Study {
    Study {
        id: StudyId::Harder,
        name: "harder disturbances",
        cases: Config::ALL
            .iter()
            .flat_map(|&c| {
                HARDER.map(|d| Case {
                    disturbance: d,
                    ..Case::table1(c, best_pair())
                })
            })
            .collect(),
    }
}

/// Every study of the job, in report order.
pub fn all(far: Operating) -> Vec<Study> {
    vec![table_i(), sensitivity(), order4(), far_point(far), harder()]
}

/// The distinct cases of `studies` (a case in two studies runs once), in
/// first-appearance order.
pub fn distinct_cases(studies: &[Study]) -> Vec<Case> {
    let mut seen = std::collections::HashSet::new();
    studies
        .iter()
        .flat_map(|s| s.cases.iter().copied())
        .filter(|c| seen.insert(c.key()))
        .collect()
}

/// The runs of every study, keyed by study and by case.
#[derive(Debug, Clone, Default)]
pub struct Runs {
    by_study: BTreeMap<StudyId, Vec<CaseRuns>>,
}

impl Runs {
    /// Files each of `runs` under every study that lists its case.
    ///
    /// # Errors
    ///
    /// If a case of a study has no run (a bug of the job).
    pub fn collect(studies: &[Study], runs: Vec<CaseRuns>) -> Result<Self> {
        let by_key: HashMap<String, CaseRuns> =
            runs.into_iter().map(|r| (r.case.key(), r)).collect();
        let mut by_study = BTreeMap::new();
        for s in studies {
            let list = s
                .cases
                .iter()
                .map(|c| {
                    by_key.get(&c.key()).cloned().ok_or_else(|| {
                        StudyError::plan(format!("no runs for the case {} of {}", c.key(), s.name))
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            by_study.insert(s.id, list);
        }
        Ok(Self { by_study })
    }

    /// The runs of a study, in its case order (empty if the job has no such study).
    pub fn study(&self, id: StudyId) -> &[CaseRuns] {
        self.by_study.get(&id).map_or(&[], Vec::as_slice)
    }

    /// The runs of a study's case with this configuration and Table I pair.
    pub fn case(&self, id: StudyId, config: Config, case: &str) -> Option<&CaseRuns> {
        self.study(id)
            .iter()
            .find(|x| x.case.config == config && x.pair().is_some_and(|p| p.case == case))
    }

    /// The Table I runs of a configuration and pair.
    pub fn table(&self, config: Config, case: &str) -> Option<&CaseRuns> {
        self.case(StudyId::TableI, config, case)
    }

    /// Every study's runs, in report order.
    pub fn iter(&self) -> impl Iterator<Item = (StudyId, &[CaseRuns])> {
        self.by_study.iter().map(|(k, v)| (*k, v.as_slice()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn studies_take_their_values_from_table_i() {
        assert_eq!(best_pair().case, "III");
        let s = sensitivity();
        let rhos: Vec<f64> = s.cases.iter().map(|c| c.rho).collect();
        assert_eq!(rhos, [0.0720, 0.0730, 0.0750]);
        assert!(s.cases.iter().all(|c| c.lambda == 0.990));
        assert_eq!(table_i().cases.len(), 10);
        assert_eq!(order4().cases.len(), 4);
        assert_eq!(harder().cases.len(), 6);
        let cases = distinct_cases(&all(Operating::Nominal));
        // far_point(Nominal) duplicates Table I's case III: run once.
        assert_eq!(cases.len(), 10 + 3 + 4 + 6);
    }

    #[test]
    fn runs_are_found_by_study_and_case_not_position() {
        let studies = [table_i(), order4()];
        let mut runs: Vec<CaseRuns> = distinct_cases(&studies)
            .into_iter()
            .map(|case| CaseRuns {
                case,
                outcomes: Vec::new(),
                models_initial: Vec::new(),
            })
            .collect();
        runs.reverse();
        let r = Runs::collect(&studies, runs).expect("every case has runs");
        let x = r
            .case(StudyId::Order4, Config::Recommended, "V")
            .expect("a case");
        assert_eq!((x.case.na, x.case.config), (3, Config::Recommended));
        assert_eq!(x.case.lambda, pair("V").lambda);
        assert_eq!(r.study(StudyId::TableI)[0].case.rho, TABLE_I[0].rho);
        assert!(r.study(StudyId::Harder).is_empty());
        assert!(Runs::collect(&[harder()], Vec::new()).is_err());
    }
}
