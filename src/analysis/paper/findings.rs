//! What `fullcar reproduce` found, as one value: every fact its summary
//! states (the jumps with settled amplitudes, the bands, the beats, the
//! class of 3.4 Hz with its exponent, the D_N ranges per class, each beside
//! the paper's own figure and the difference; the stiffness check; the
//! parameter ranking), computed once from the runs' results. Its
//! serialisation is `summary.json`; `output::summary` renders the same
//! value as `summary.txt`, so the two files cannot state different facts.
//! Fields marked `serde(skip)` are what only the text lists (the branches'
//! bifurcations, which `fig2_branches.points.json` holds in full) or how
//! the text joins facts (which explanation belongs to which jump).

use super::{
    counterpart, extent, largest_difference, paper_matches, stiffness_bands, stiffness_groups,
    stiffness_largest_shift, Match, StiffnessSweep, BEATS_DOWN, BEATS_UP, CHAOS_D_N,
    STIFFNESS_RANGE, UNSTABLE_DOWN,
};
use crate::analysis::bifurcation::Classes;
use crate::analysis::branches::Family;
use crate::analysis::chaos::Cell;
use crate::analysis::explain::{Cited, Edge, Explanation};
use crate::analysis::sensitivity::Change;
use crate::analysis::sweep::{Band, Direction, Jump, SweepRow};
use crate::analysis::verdict::Class;
use crate::analysis::windows::WindowReport;
use crate::model::Params;
use serde::{Serialize, Serializer};

/// The results `reproduce` computed, from which [`Findings`] are drawn.
pub struct Evidence<'a> {
    /// The parameters (amplitude and angles stated).
    pub base: Params,
    /// The longest step (s).
    pub dt_max: f64,
    /// The fewest steps per period.
    pub min_steps: u32,
    /// The sweep's step (Hz).
    pub step: f64,
    /// Both sweeps' rows.
    pub rows: &'a [SweepRow],
    /// Their jumps.
    pub jumps: &'a [Jump],
    /// Their bands.
    pub bands: &'a [Band],
    /// How the sweep's windows went (None: settled serially).
    pub windows: Option<WindowReport>,
    /// The period-1 branch over the sweep's range and its doublings' branches.
    pub family: &'a Family,
    /// The sweep's jumps and band edges, explained by the branches.
    pub explained: &'a [Explanation],
    /// 3.4 Hz from rest.
    pub at_3_4: Cell,
    /// Exponent runs at frequencies inside the paper's beat ranges.
    pub beats: Vec<(f64, Cell)>,
    /// Fig. 4's classes over D_N.
    pub classes: &'a Classes,
    /// The stiffness check's sweeps.
    pub stiffness: &'a [StiffnessSweep],
    /// Fig. 5's ranking.
    pub ranking: Vec<Change>,
    /// Fig. 5's unscaled class.
    pub baseline: Class,
    /// Seconds per part, in the order run.
    pub timing: Vec<(&'static str, f64)>,
}

/// Everything the summary states.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Findings {
    /// The settings the figures were computed at.
    pub settings: Settings,
    /// Fig. 2: the sweeps, their jumps and bands, the paper's figures.
    pub sweep: SweepFindings,
    /// Fig. 3: 3.4 Hz from rest.
    pub at_3_4_hz: AtFrequency,
    /// Fig. 4: the classes over D_N.
    pub bifurcation_d_n: BifurcationFindings,
    /// How far ±10 % suspension stiffness moves the jumps and bands.
    pub stiffness_check: StiffnessFindings,
    /// Fig. 5: which single parameter change removes the chaos.
    pub sensitivity_3_4_hz: SensitivityFindings,
    /// Seconds per part, in the order run (JSON: an object by part).
    #[serde(serialize_with = "as_map")]
    pub timing_s: Vec<(String, f64)>,
}

fn as_map<S: Serializer>(v: &[(String, f64)], s: S) -> Result<S::Ok, S::Error> {
    s.collect_map(v.iter().map(|(k, x)| (k, x)))
}

/// The settings of the figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settings {
    /// Road amplitude (m).
    pub amplitude_m: f64,
    /// Road angle alpha (deg).
    pub alpha_deg: f64,
    /// Road angle beta (deg).
    pub beta_deg: f64,
    /// The longest step (s).
    pub dt_max_s: f64,
    /// The fewest steps per period.
    pub min_steps: u32,
    /// The sweeps' step (Hz).
    pub sweep_step_hz: f64,
}

/// A jump of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JumpFact {
    /// `up` or `down`.
    pub direction: &'static str,
    /// The last frequency before it (Hz).
    pub frequency_before_hz: f64,
    /// The first after it (Hz).
    pub frequency_after_hz: f64,
    /// Settled max |z_s| before (m).
    pub max_z_s_before_m: f64,
    /// And after (m).
    pub max_z_s_after_m: f64,
    /// The class before.
    pub class_before: String,
    /// The class after.
    pub class_after: String,
    /// Its explanation's index in [`SweepFindings::explanations`].
    #[serde(skip)]
    pub explanation: Option<usize>,
}

impl JumpFact {
    fn new(j: &Jump, explained: &[Explanation]) -> Self {
        let explanation = explained.iter().position(|e| {
            e.edge == Edge::Jump
                && e.direction == j.direction
                && e.last == j.f_before
                && e.first == j.f_after
        });
        JumpFact {
            direction: j.direction.name(),
            frequency_before_hz: j.f_before,
            frequency_after_hz: j.f_after,
            max_z_s_before_m: j.before,
            max_z_s_after_m: j.after,
            class_before: j.class_before.to_string(),
            class_after: j.class_after.to_string(),
            explanation,
        }
    }

    /// Midway between the frequencies on either side (Hz).
    pub fn at(&self) -> f64 {
        0.5 * (self.frequency_before_hz + self.frequency_after_hz)
    }
}

/// Rows of one class in a band.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassRows {
    /// The class.
    pub class: String,
    /// Its rows.
    pub rows: usize,
}

/// A band of a sweep: consecutive rows of one regime.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BandFact {
    /// `up` or `down`.
    pub direction: &'static str,
    /// Its first row's frequency (Hz), in sweep order.
    pub from_hz: f64,
    /// Its last row's (Hz).
    pub to_hz: f64,
    /// Its rows.
    pub rows: usize,
    /// Its class (the majority's, or "mixed").
    pub class: String,
    /// Its rows by class.
    pub composition: Vec<ClassRows>,
    /// The composition in words ("chaotic 300, period-9 40").
    #[serde(skip)]
    pub composition_text: String,
    /// The explanations of its start and its end (indices in
    /// [`SweepFindings::explanations`]).
    #[serde(skip)]
    pub start: Option<usize>,
    /// The explanation of its end.
    #[serde(skip)]
    pub end: Option<usize>,
}

impl BandFact {
    fn new(b: &Band, explained: &[Explanation]) -> Self {
        let (lo, hi) = (b.from.min(b.to), b.from.max(b.to));
        let of = |edge: Edge| {
            explained.iter().position(|e| {
                let row = if edge == Edge::BandStart {
                    e.first
                } else {
                    e.last
                };
                e.direction == b.direction && e.edge == edge && (lo..=hi).contains(&row)
            })
        };
        BandFact {
            direction: b.direction.name(),
            from_hz: b.from,
            to_hz: b.to,
            rows: b.rows(),
            class: b.label(),
            composition: b
                .classes
                .iter()
                .map(|(c, n)| ClassRows {
                    class: c.to_string(),
                    rows: *n,
                })
                .collect(),
            composition_text: b.composition(),
            start: of(Edge::BandStart),
            end: of(Edge::BandEnd),
        }
    }

    fn all(bands: &[Band], explained: &[Explanation]) -> Vec<BandFact> {
        bands.iter().map(|b| BandFact::new(b, explained)).collect()
    }

    /// Its low and high frequency (Hz).
    pub fn span(&self) -> (f64, f64) {
        (self.from_hz.min(self.to_hz), self.from_hz.max(self.to_hz))
    }
}

/// An exponent run at one frequency from rest.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AtFrequency {
    /// The frequency (Hz); not in Fig. 3's JSON.
    #[serde(rename = "frequency_hz", skip_serializing_if = "Option::is_none")]
    pub frequency: Option<f64>,
    /// Its class.
    pub class: String,
    /// Its largest Lyapunov exponent (1/s), where computed.
    pub lyapunov: Option<f64>,
    /// That exponent's standard error (1/s).
    pub lyapunov_se: Option<f64>,
    /// Its sign as decided (positive, negative, zero, undecided).
    pub exponent_sign: &'static str,
    /// Periods it ran.
    pub periods: u32,
    /// The paper's class there (Fig. 3 only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paper: Option<&'static str>,
}

impl AtFrequency {
    fn new(frequency: Option<f64>, c: &Cell, paper: Option<&'static str>) -> Self {
        AtFrequency {
            frequency,
            class: c.class.to_string(),
            lyapunov: c.exponent.map(|e| e.value),
            lyapunov_se: c.exponent.map(|e| e.se),
            exponent_sign: c.sign().name(),
            periods: c.periods,
            paper,
        }
    }
}

/// Rows of both sweeps inside the paper's beat ranges, by class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BeatRows {
    /// All of them.
    pub rows: usize,
    /// Periodic ones.
    pub periodic: usize,
    /// Quasi-periodic ones.
    pub quasi_periodic: usize,
    /// Chaotic ones.
    pub chaotic: usize,
    /// Unsettled ones.
    pub unsettled: usize,
}

/// Whether beats (quasi-periodic bands) exist, against the paper's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Beats {
    /// Whether any quasi-periodic band exists in 0.01-15 Hz.
    pub exist: bool,
    /// Those bands.
    pub bands: Vec<BandFact>,
    /// The paper's beats on the upward sweep (Hz).
    pub paper_up_hz: [f64; 2],
    /// And on the downward sweep (Hz).
    pub paper_down_hz: [f64; 2],
    /// Exponent runs inside the paper's ranges.
    pub exponents_in_paper_range: Vec<AtFrequency>,
    /// The sweeps' rows inside the paper's ranges (None: no row is).
    #[serde(skip)]
    pub rows_in_paper_range: Option<BeatRows>,
}

/// One of the paper's figures beside fullcar's nearest counterpart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MatchFact {
    /// What the paper reports ("jump up", "jump down").
    pub what: &'static str,
    /// The paper's frequency (Hz).
    pub paper_hz: f64,
    /// fullcar's nearest transition (Hz), if it found one.
    pub fullcar_hz: Option<f64>,
    /// Its kind ("jump", "band edge").
    pub fullcar_kind: Option<&'static str>,
    /// fullcar's less the paper's (Hz).
    pub difference_hz: Option<f64>,
}

impl From<&Match> for MatchFact {
    fn from(m: &Match) -> Self {
        MatchFact {
            what: m.what,
            paper_hz: m.paper,
            fullcar_hz: m.fullcar.map(|t| t.frequency),
            fullcar_kind: m.fullcar.map(|t| t.kind),
            difference_hz: m.difference(),
        }
    }
}

/// The single stiffness scaling whose sweeps come nearest the paper's
/// jumps: the one whose largest difference from a paper figure is least.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BestScaling {
    /// The springs' scale.
    pub scale: f64,
    /// Each paper figure beside that scaling's nearest transition.
    pub paper_comparison: Vec<MatchFact>,
    /// The largest |difference| there (Hz; null: a figure has no
    /// counterpart at any scale).
    pub largest_difference_hz: Option<f64>,
}

fn best_scaling(runs: &[StiffnessSweep]) -> Option<BestScaling> {
    runs.iter()
        .map(|r| {
            let m = paper_matches(&r.jumps, &r.bands, r.step);
            (largest_difference(&m), r.scale, m)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(largest, scale, m)| BestScaling {
            scale,
            paper_comparison: m.iter().map(MatchFact::from).collect(),
            largest_difference_hz: largest.is_finite().then_some(largest),
        })
}

/// A bifurcation an explanation cites.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CitedFact {
    /// Its type (fold, period doubling, Neimark-Sacker).
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// Where (Hz).
    pub frequency_hz: f64,
    /// The step grid's error of `frequency_hz` (Hz), where it was measured.
    pub frequency_error_hz: Option<f64>,
    /// The period of the orbit that bifurcates.
    pub period: u32,
    /// The branch it lies on.
    pub branch: usize,
    /// `below` or `above`: the side on which the orbit is stable.
    pub stable_side: &'static str,
    /// The branch's max |z_s| there (m).
    pub branch_max_z_s_m: Option<f64>,
}

impl From<&Cited> for CitedFact {
    fn from(c: &Cited) -> Self {
        CitedFact {
            kind: c.kind.name(),
            frequency_hz: c.value,
            frequency_error_hz: c.error,
            period: c.period,
            branch: c.branch,
            stable_side: if c.stable_below { "below" } else { "above" },
            branch_max_z_s_m: c.amplitude,
        }
    }
}

/// A bifurcation considered and rejected, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rejected {
    /// The bifurcation.
    pub landmark: CitedFact,
    /// Why not.
    pub why: &'static str,
}

/// The nearest bifurcation where none explains an edge.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Nearest {
    /// The bifurcation.
    pub landmark: CitedFact,
    /// How far from the edge (Hz).
    pub distance_hz: f64,
}

/// The stable orbit of the continued branches an edge lands on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lands {
    /// Its period.
    pub period: u32,
    /// Its branch.
    pub branch: usize,
    /// The branch's max |z_s| there (m).
    pub branch_max_z_s_m: f64,
}

/// What explains a jump or a band edge.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExplanationFact {
    /// `up` or `down`.
    pub direction: &'static str,
    /// `jump`, `band start` or `band end`.
    pub edge: &'static str,
    /// The band's class, for band edges.
    pub band: Option<String>,
    /// The last row before the edge (Hz).
    pub last_row_hz: f64,
    /// The first row after it (Hz).
    pub first_row_hz: f64,
    /// Max |z_s| before (m).
    pub max_z_s_before_m: f64,
    /// And after (m).
    pub max_z_s_after_m: f64,
    /// The bifurcations that cause it.
    pub causes: Vec<CitedFact>,
    /// Those considered and rejected.
    pub rejected: Vec<Rejected>,
    /// The nearest, where none explains it.
    pub nearest: Option<Nearest>,
    /// The stable orbit it lands on.
    pub lands_on: Option<Lands>,
}

impl From<&Explanation> for ExplanationFact {
    fn from(e: &Explanation) -> Self {
        ExplanationFact {
            direction: e.direction.name(),
            edge: match e.edge {
                Edge::Jump => "jump",
                Edge::BandStart => "band start",
                Edge::BandEnd => "band end",
            },
            band: e.band.clone(),
            last_row_hz: e.last,
            first_row_hz: e.first,
            max_z_s_before_m: e.before,
            max_z_s_after_m: e.after,
            causes: e.causes.iter().map(CitedFact::from).collect(),
            rejected: e
                .rejected
                .iter()
                .map(|(c, why)| Rejected {
                    landmark: c.into(),
                    why,
                })
                .collect(),
            nearest: e.nearest.as_ref().map(|(c, d)| Nearest {
                landmark: c.into(),
                distance_hz: *d,
            }),
            lands_on: e.lands_on.map(|l| Lands {
                period: l.period,
                branch: l.branch,
                branch_max_z_s_m: l.amplitude,
            }),
        }
    }
}

/// A bifurcation on a continued branch where stability changes.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchPoint {
    /// Its type.
    pub kind: &'static str,
    /// Where (Hz).
    pub value: f64,
    /// The step grid's error of `value` (Hz), where it was measured.
    pub error: Option<f64>,
    /// `stable below` or `stable above`.
    pub side: &'static str,
}

/// A continued branch, as the summary lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchFact {
    /// The orbit's period.
    pub period: u32,
    /// Its lowest and highest frequency (Hz).
    pub span: (f64, f64),
    /// The doubling it was born at (Hz).
    pub born_at: Option<f64>,
    /// That doubling's step grid's error (Hz), where measured.
    pub born_error: Option<f64>,
    /// Its points.
    pub points: usize,
    /// Its bifurcations where stability changes.
    pub bifurcations: Vec<BranchPoint>,
    /// Bifurcations between unstable stretches, counted.
    pub hidden: usize,
}

fn branch_facts(family: &Family) -> Vec<BranchFact> {
    family
        .branches
        .iter()
        .map(|f| {
            let b = &f.branch;
            let values = b.points.iter().map(|p| p.value);
            let lo = values.clone().fold(f64::INFINITY, f64::min);
            let hi = values.fold(f64::NEG_INFINITY, f64::max);
            let mut hidden = 0;
            let mut bifurcations = Vec::new();
            for x in &b.bifurcations {
                match b.stable_below(x) {
                    Some(below) => bifurcations.push(BranchPoint {
                        kind: x.kind.name(),
                        value: x.value,
                        error: x.grid.map(|g| g.error),
                        side: if below {
                            "stable below"
                        } else {
                            "stable above"
                        },
                    }),
                    None => hidden += 1,
                }
            }
            BranchFact {
                period: f.period,
                span: (lo, hi),
                born_at: f.born_at,
                born_error: f.born_error,
                points: b.points.len(),
                bifurcations,
                hidden,
            }
        })
        .collect()
}

/// The region of the paper's downward sweep beside fullcar's band.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Region {
    /// The paper's (Hz).
    pub paper_hz: [f64; 2],
    /// fullcar's aperiodic band that overlaps it most.
    pub fullcar: Option<BandFact>,
}

/// Fig. 2's findings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepFindings {
    /// How its windows went (None: settled serially).
    pub windows: Option<WindowReport>,
    /// Both sweeps' jumps.
    pub jumps: Vec<JumpFact>,
    /// Both sweeps' bands.
    pub bands: Vec<BandFact>,
    /// The beats.
    pub beats: Beats,
    /// The paper's jumps beside fullcar's nearest transitions.
    pub paper_comparison: Vec<MatchFact>,
    /// What explains each jump and band edge.
    pub explanations: Vec<ExplanationFact>,
    /// The file with the continued branches' points.
    pub branches_file: &'static str,
    /// The paper's unstable region and fullcar's band.
    pub unstable_region_down: Region,
    /// The continued branches (text only).
    #[serde(skip)]
    pub branches: Vec<BranchFact>,
    /// Branches not continued, and why (text only).
    #[serde(skip)]
    pub skipped: Vec<String>,
    /// The largest |difference| from the paper's jumps (Hz; None: a paper
    /// figure has no counterpart).
    #[serde(skip)]
    pub largest_difference_hz: Option<f64>,
}

/// A run of consecutive D_N values of one class.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassStretch {
    /// Its first value.
    pub from: f64,
    /// Its last value.
    pub to: f64,
    /// How many values.
    pub values: usize,
    /// The class.
    pub class: String,
}

/// Fig. 4's findings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BifurcationFindings {
    /// The values' classes as runs.
    pub runs: Vec<ClassStretch>,
    /// The first and last chaotic value.
    pub chaotic_extent: Option<[f64; 2]>,
    /// The paper's chaotic range.
    pub paper_chaotic: [f64; 2],
    /// How many values were run.
    #[serde(skip)]
    pub values: usize,
}

/// One stiffness scale's sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StiffnessScale {
    /// The springs' scale.
    pub scale: f64,
    /// Its step (Hz).
    pub step_hz: f64,
    /// Its jumps.
    pub jumps: Vec<JumpFact>,
    /// Its bands.
    pub bands: Vec<BandFact>,
}

/// Jumps of one direction and class change at each scale.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JumpGroup {
    /// `up` or `down`.
    pub direction: &'static str,
    /// The class before.
    pub class_before: String,
    /// The class after.
    pub class_after: String,
    /// Each scale's jump frequencies (Hz).
    pub frequencies_hz_per_scale: Vec<Vec<f64>>,
}

/// The stiffness check's findings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StiffnessFindings {
    /// Its frequency range (Hz).
    pub range_hz: [f64; 2],
    /// Its sweeps.
    pub runs: Vec<StiffnessScale>,
    /// Their jumps grouped.
    pub jump_groups: Vec<JumpGroup>,
    /// The downward sweep's unstable band at each scale (Hz).
    pub unstable_band_down_hz_per_scale: Vec<Option<[f64; 2]>>,
    /// The largest shift of a jump or band edge from the unscaled run (Hz).
    pub largest_shift_hz: f64,
    /// The scaling nearest the paper, and how far its figures remain.
    pub best_scaling: Option<BestScaling>,
}

/// One parameter's nearest change that removes the chaos.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RankedChange {
    /// The parameter.
    pub key: &'static str,
    /// The scale, if any in the range removes it.
    pub scale: Option<f64>,
    /// That change in percent.
    pub change_percent: Option<f64>,
    /// Its error in percentage points (half the threshold's bracket; None
    /// at the scan's resolution where no bisection was possible).
    pub change_error_percent: Option<f64>,
    /// The class there.
    pub class: Option<String>,
    /// The scale where the settled stretch beyond it ends.
    pub settled_to: Option<f64>,
    /// Settled windows nearer 1 passed over: chaos returned within the stretch.
    pub narrower_windows: usize,
}

/// Fig. 5's findings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensitivityFindings {
    /// The unscaled class.
    pub unscaled: String,
    /// Every parameter, the smallest change first.
    pub ranking: Vec<RankedChange>,
}

fn beat_rows(rows: &[SweepRow]) -> Option<BeatRows> {
    let inside: Vec<&SweepRow> = rows
        .iter()
        .filter(|r| {
            let (lo, hi) = match r.direction {
                Direction::Up => BEATS_UP,
                Direction::Down => BEATS_DOWN,
            };
            (lo..=hi).contains(&r.frequency)
        })
        .collect();
    if inside.is_empty() {
        return None;
    }
    let count = |c: &dyn Fn(&SweepRow) -> bool| inside.iter().filter(|r| c(r)).count();
    Some(BeatRows {
        rows: inside.len(),
        periodic: count(&|r| r.class.is_periodic()),
        quasi_periodic: count(&|r| r.class == Class::QuasiPeriodic),
        chaotic: count(&|r| r.class == Class::Chaotic),
        unsettled: count(&|r| r.class == Class::Unsettled),
    })
}

fn pair(p: (f64, f64)) -> [f64; 2] {
    [p.0, p.1]
}

fn sweep_findings(e: &Evidence) -> SweepFindings {
    let matches = paper_matches(e.jumps, e.bands, e.step);
    let qp: Vec<BandFact> = e
        .bands
        .iter()
        .filter(|b| b.label() == Class::QuasiPeriodic.to_string())
        .map(|b| BandFact::new(b, e.explained))
        .collect();
    let largest = largest_difference(&matches);
    let largest_difference_hz = largest.is_finite().then_some(largest);
    SweepFindings {
        windows: e.windows,
        jumps: e
            .jumps
            .iter()
            .map(|j| JumpFact::new(j, e.explained))
            .collect(),
        bands: BandFact::all(e.bands, e.explained),
        beats: Beats {
            exist: !qp.is_empty(),
            bands: qp,
            paper_up_hz: pair(BEATS_UP),
            paper_down_hz: pair(BEATS_DOWN),
            exponents_in_paper_range: e
                .beats
                .iter()
                .map(|(f, c)| AtFrequency::new(Some(*f), c, None))
                .collect(),
            rows_in_paper_range: beat_rows(e.rows),
        },
        paper_comparison: matches.iter().map(MatchFact::from).collect(),
        explanations: e.explained.iter().map(ExplanationFact::from).collect(),
        branches_file: "fig2_branches.points.json",
        unstable_region_down: Region {
            paper_hz: pair(UNSTABLE_DOWN),
            fullcar: counterpart(Direction::Down, e.bands, UNSTABLE_DOWN)
                .map(|b| BandFact::new(b, e.explained)),
        },
        branches: branch_facts(e.family),
        skipped: e.family.skipped.iter().map(|s| s.describe()).collect(),
        largest_difference_hz,
    }
}

fn stiffness_findings(runs: &[StiffnessSweep]) -> StiffnessFindings {
    StiffnessFindings {
        range_hz: pair(STIFFNESS_RANGE),
        runs: runs
            .iter()
            .map(|r| StiffnessScale {
                scale: r.scale,
                step_hz: r.step,
                jumps: r.jumps.iter().map(|j| JumpFact::new(j, &[])).collect(),
                bands: BandFact::all(&r.bands, &[]),
            })
            .collect(),
        jump_groups: stiffness_groups(runs)
            .into_iter()
            .map(|g| JumpGroup {
                direction: g.key.0.name(),
                class_before: g.key.1.to_string(),
                class_after: g.key.2.to_string(),
                frequencies_hz_per_scale: g.per_scale,
            })
            .collect(),
        unstable_band_down_hz_per_scale: stiffness_bands(runs)
            .into_iter()
            .map(|(_, b)| b.map(pair))
            .collect(),
        largest_shift_hz: stiffness_largest_shift(runs),
        best_scaling: best_scaling(runs),
    }
}

impl Findings {
    /// The findings of `e`.
    pub fn new(e: &Evidence) -> Findings {
        let p = &e.base;
        let runs = e.classes.stretches();
        Findings {
            settings: Settings {
                amplitude_m: p.amplitude,
                alpha_deg: p.alpha,
                beta_deg: p.beta,
                dt_max_s: e.dt_max,
                min_steps: e.min_steps,
                sweep_step_hz: e.step,
            },
            sweep: sweep_findings(e),
            at_3_4_hz: AtFrequency::new(None, &e.at_3_4, Some("chaotic")),
            bifurcation_d_n: BifurcationFindings {
                runs: runs
                    .iter()
                    .map(|(a, z, n, c)| ClassStretch {
                        from: *a,
                        to: *z,
                        values: *n,
                        class: c.to_string(),
                    })
                    .collect(),
                chaotic_extent: extent(&runs, Class::Chaotic).map(pair),
                paper_chaotic: pair(CHAOS_D_N),
                values: e.classes.values.len(),
            },
            stiffness_check: stiffness_findings(e.stiffness),
            sensitivity_3_4_hz: SensitivityFindings {
                unscaled: e.baseline.to_string(),
                ranking: e
                    .ranking
                    .iter()
                    .map(|c| RankedChange {
                        key: c.key,
                        scale: c.nearest.map(|n| n.edge.scale()),
                        change_percent: c.percent(),
                        change_error_percent: c.percent_error(),
                        class: c.nearest.map(|n| n.class.to_string()),
                        settled_to: c.nearest.map(|n| n.until.scale()),
                        narrower_windows: c.nearest.map_or(0, |n| n.narrower),
                    })
                    .collect(),
            },
            timing_s: e.timing.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        }
    }
}
