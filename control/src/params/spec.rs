//! What the parameter table says about each tunable value, and the macro that turns the table
//! into the parameter structs, their defaults and [`PARAMS`](super::PARAMS).

use super::ControllerParams;

/// Where a default value comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// Given by the thesis, at the place named.
    Thesis(&'static str),
    /// The thesis leaves it open; the value is a documented choice.
    ThesisSilent,
}

impl Source {
    /// Short text for tooltips and tables ("thesis, Table 3.2" or "thesis-silent").
    pub fn describe(self) -> &'static str {
        match self {
            Self::Thesis(at) => at,
            Self::ThesisSilent => "thesis-silent",
        }
    }
}

/// Where the workbench's instrument panel shows a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Panel {
    /// In the main block, always visible (the values the thesis's operators tuned).
    Main,
    /// In the "all parameters" block, folded by default.
    More,
}

/// One tunable parameter: everything the file loader, the validation, the instrument panel and
/// the documentation need to know about it, written once.
#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    /// Dotted TOML path, as in parameter files (`velocity.k_v`).
    pub path: &'static str,
    /// Symbol shown on the panel (`K_v`); unique, and the label UI tests find the field by.
    pub symbol: &'static str,
    /// Unit of the value as the operator reads it (the file's unit).
    pub unit: &'static str,
    /// Smallest value accepted from a file or the panel.
    pub min: f64,
    /// Largest value accepted.
    pub max: f64,
    /// Why the range is what it is, when that is not obvious ("" otherwise).
    pub range_note: &'static str,
    /// Range of the panel's slider: a convenience for dragging, never a limit. A value outside
    /// it (but inside `min..=max`) is kept exactly as loaded or typed.
    pub slider: (f64, f64),
    /// Default value (Table 3.2's P+DOB row where the thesis gives one).
    pub default: f64,
    /// Where the default comes from.
    pub source: Source,
    /// Thesis equation or section the parameter enters ("" if none).
    pub equation: &'static str,
    /// Where the panel shows it.
    pub panel: Panel,
    /// What the parameter is (the field's doc comment).
    pub doc: &'static str,
    /// Reads the value from a set.
    pub get: fn(&ControllerParams) -> f64,
    /// Writes the value into a set.
    pub set: fn(&mut ControllerParams, f64),
}

impl ParamSpec {
    /// Whether `value` is finite and within `min..=max`.
    pub fn accepts(&self, value: f64) -> bool {
        value.is_finite() && value >= self.min && value <= self.max
    }
}

/// Generates, from one table, the parameter struct of each section (fields with their docs),
/// its `Default` (the table's defaults) and the flat list [`PARAMS`](super::PARAMS).
///
/// A section may carry fields that are not numbers (`extra`); they have a type and a default
/// and are validated by their type alone.
macro_rules! param_table {
    ($(
        $(#[doc = $sdoc:literal])*
        $Struct:ident $section:ident {
            $( extra {
                $( $(#[doc = $xdoc:literal])+ $xfield:ident : $xty:ty = $xdef:expr; )*
            } )?
            $(
                $(#[doc = $doc:literal])+
                $field:ident: $symbol:literal [$unit:literal]
                    in $lo:literal ..= $hi:literal $(($note:literal))?,
                    slider $slo:literal ..= $shi:literal,
                    default $def:literal ($source:expr), $eq:literal, $panel:ident;
            )*
        }
    )*) => {
        $(
            $(#[doc = $sdoc])*
            #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
            #[serde(deny_unknown_fields, default)]
            pub struct $Struct {
                $( $( $(#[doc = $xdoc])+ pub $xfield: $xty, )* )?
                $(
                    $(#[doc = $doc])+
                    #[doc = ""]
                    #[doc = concat!("Unit ", $unit, "; accepted ", stringify!($lo), " to ",
                        stringify!($hi), "; default ", stringify!($def), ".")]
                    pub $field: f64,
                )*
            }

            impl Default for $Struct {
                fn default() -> Self {
                    Self {
                        $( $( $xfield: $xdef, )* )?
                        $( $field: $def, )*
                    }
                }
            }
        )*

        /// Every numeric parameter, in file and panel order: the one table that validation,
        /// the instrument panel and the docs are generated from.
        pub static PARAMS: &[$crate::params::ParamSpec] = &[
            $( $(
                $crate::params::ParamSpec {
                    path: concat!(stringify!($section), ".", stringify!($field)),
                    symbol: $symbol,
                    unit: $unit,
                    min: $lo,
                    max: $hi,
                    range_note: concat!("" $(, $note)?),
                    slider: ($slo, $shi),
                    default: $def,
                    source: $source,
                    equation: $eq,
                    panel: $crate::params::Panel::$panel,
                    doc: concat!($($doc),+),
                    get: |p| p.$section.$field,
                    set: |p, v| p.$section.$field = v,
                },
            )* )*
        ];
    };
}

pub(crate) use param_table;
