//! modelDescription.xml of a unit, for FMI 2.0 or FMI 3.0 Co-Simulation, written from the
//! [`Layout`] (the template is this code: one element per variable).

use crate::instance::LOG_CATEGORIES;
use crate::layout::{Causality, Layout, VarType};
use crate::units::Unit;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The FMI version of an FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0.
    V2,
    /// FMI 3.0.
    V3,
}

impl FmiVersion {
    /// The folder of the linux x86-64 binary in the FMU (`binaries/<this>/`).
    pub fn linux_platform(self) -> &'static str {
        match self {
            FmiVersion::V2 => "linux64",
            FmiVersion::V3 => "x86_64-linux",
        }
    }
}

/// `x` escaped for an XML attribute.
fn esc(x: &str) -> String {
    let mut s = String::with_capacity(x.len());
    for c in x.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            _ => s.push(c),
        }
    }
    s
}

/// A double in xs:double syntax (round-trip exact).
pub fn num(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "INF".into() } else { "-INF".into() }
    } else {
        format!("{x:?}")
    }
}

fn units(layout: &Layout) -> BTreeMap<String, Unit> {
    layout
        .vars
        .iter()
        .filter_map(|v| v.unit)
        .map(|u| (u.name(), u))
        .collect()
}

fn unit_definitions(out: &mut String, layout: &Layout) {
    out.push_str("  <UnitDefinitions>\n");
    for (name, u) in units(layout) {
        let mut attrs = String::new();
        for (sym, e) in ["kg", "m", "s", "A", "rad"].iter().zip(u.exp) {
            if e != 0 {
                let _ = write!(attrs, " {sym}=\"{e}\"");
            }
        }
        let _ = writeln!(
            out,
            "    <Unit name=\"{}\"><BaseUnit{attrs}/></Unit>",
            esc(&name)
        );
    }
    out.push_str("  </UnitDefinitions>\n");
}

fn log_categories(out: &mut String) {
    out.push_str("  <LogCategories>\n");
    for (n, d) in LOG_CATEGORIES {
        let _ = writeln!(
            out,
            "    <Category name=\"{n}\" description=\"{}\"/>",
            esc(d)
        );
    }
    out.push_str("  </LogCategories>\n");
}

fn start_text(ty: VarType, x: f64) -> String {
    match ty {
        VarType::Float64 => num(x),
        VarType::Int32 => format!("{}", x as i64),
        VarType::Bool => if x != 0.0 { "true" } else { "false" }.into(),
    }
}

/// causality, variability, initial attributes and whether the start value is written.
fn cvi(c: Causality, ty: VarType) -> (&'static str, &'static str, Option<&'static str>, bool) {
    let discrete_input = if ty == VarType::Float64 {
        "continuous"
    } else {
        "discrete"
    };
    match c {
        Causality::Independent => ("independent", "continuous", None, false),
        Causality::Parameter => ("parameter", "fixed", Some("exact"), true),
        Causality::Input => ("input", discrete_input, None, true),
        Causality::Output => ("output", "discrete", Some("calculated"), false),
    }
}

fn header(
    out: &mut String,
    layout: &Layout,
    version: FmiVersion,
    model_identifier: &str,
    description: &str,
) {
    let guid = layout.guid();
    let tool = format!("wheeldiag {}", env!("CARGO_PKG_VERSION"));
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let (v, token) = match version {
        FmiVersion::V2 => ("2.0", format!("guid=\"{guid}\"")),
        FmiVersion::V3 => ("3.0", format!("instantiationToken=\"{guid}\"")),
    };
    let extra = match version {
        FmiVersion::V2 => " numberOfEventIndicators=\"0\"",
        FmiVersion::V3 => "",
    };
    let _ = writeln!(
        out,
        "<fmiModelDescription fmiVersion=\"{v}\" modelName=\"{model_identifier}\" {token} description=\"{}\" version=\"{}\" generationTool=\"{tool}\" variableNamingConvention=\"structured\"{extra}>",
        esc(description),
        env!("CARGO_PKG_VERSION"),
    );
    match version {
        FmiVersion::V2 => {
            let _ = writeln!(
                out,
                "  <CoSimulation modelIdentifier=\"{model_identifier}\" needsExecutionTool=\"false\" canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\"/>"
            );
        }
        FmiVersion::V3 => {
            let _ = writeln!(
                out,
                "  <CoSimulation modelIdentifier=\"{model_identifier}\" needsExecutionTool=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"false\" providesDirectionalDerivatives=\"false\" providesAdjointDerivatives=\"false\" providesPerElementDependencies=\"false\" canHandleVariableCommunicationStepSize=\"true\" maxOutputDerivativeOrder=\"0\" providesIntermediateUpdate=\"false\" mightReturnEarlyFromDoStep=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\" hasEventMode=\"false\" providesEvaluateDiscreteStates=\"false\"/>"
            );
        }
    }
}

/// The sample period parameter's value (the default experiment's step).
fn step_size(layout: &Layout) -> f64 {
    layout
        .vars
        .get(layout.first_param)
        .map(|v| v.start)
        .unwrap_or(1e-3)
}

/// modelDescription.xml of `layout` for `version`, the binary called `model_identifier`.
pub fn model_description(
    layout: &Layout,
    version: FmiVersion,
    model_identifier: &str,
    description: &str,
) -> String {
    let mut out = String::with_capacity(64 * 1024);
    header(&mut out, layout, version, model_identifier, description);
    unit_definitions(&mut out, layout);
    log_categories(&mut out);
    let _ = writeln!(
        out,
        "  <DefaultExperiment startTime=\"0.0\" stepSize=\"{}\"/>",
        num(step_size(layout))
    );
    out.push_str("  <ModelVariables>\n");
    let mut outputs = Vec::new();
    for (vr, v) in layout.vars.iter().enumerate() {
        let (c, var, init, start) = cvi(v.causality, v.ty);
        if v.causality == Causality::Output {
            outputs.push(vr);
        }
        let mut attrs = format!(
            "name=\"{}\" valueReference=\"{vr}\" causality=\"{c}\" variability=\"{var}\"",
            esc(&v.name)
        );
        if let Some(i) = init {
            let _ = write!(attrs, " initial=\"{i}\"");
        }
        if !v.description.is_empty() {
            let _ = write!(attrs, " description=\"{}\"", esc(&v.description));
        }
        let mut type_attrs = String::new();
        if start {
            let _ = write!(type_attrs, " start=\"{}\"", start_text(v.ty, v.start));
        }
        if let Some(u) = v.unit {
            let _ = write!(type_attrs, " unit=\"{}\"", esc(&u.name()));
        }
        match version {
            FmiVersion::V2 => {
                let t = match v.ty {
                    VarType::Float64 => "Real",
                    VarType::Int32 => "Integer",
                    VarType::Bool => "Boolean",
                };
                let _ = writeln!(
                    out,
                    "    <!-- {} --><ScalarVariable {attrs}><{t}{type_attrs}/></ScalarVariable>",
                    vr + 1
                );
            }
            FmiVersion::V3 => {
                let t = match v.ty {
                    VarType::Float64 => "Float64",
                    VarType::Int32 => "Int32",
                    VarType::Bool => "Boolean",
                };
                let _ = writeln!(out, "    <{t} {attrs}{type_attrs}/>");
            }
        }
    }
    out.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    match version {
        FmiVersion::V2 => {
            // Indices are 1-based positions in ModelVariables. No direct feedthrough: the
            // outputs after a step are those of the inputs at its start.
            out.push_str("    <Outputs>\n");
            for vr in &outputs {
                let _ = writeln!(
                    out,
                    "      <Unknown index=\"{}\" dependencies=\"\"/>",
                    vr + 1
                );
            }
            out.push_str("    </Outputs>\n    <InitialUnknowns>\n");
            for vr in &outputs {
                let _ = writeln!(out, "      <Unknown index=\"{}\"/>", vr + 1);
            }
            out.push_str("    </InitialUnknowns>\n");
        }
        FmiVersion::V3 => {
            for vr in &outputs {
                let _ = writeln!(
                    out,
                    "    <Output valueReference=\"{vr}\" dependencies=\"\"/>"
                );
            }
            for vr in &outputs {
                let _ = writeln!(out, "    <InitialUnknown valueReference=\"{vr}\"/>");
            }
        }
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    out
}
