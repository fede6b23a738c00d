//! [`UsageError`], and clap's multi-line errors written on one line.

use clap::error::{ContextKind, ContextValue, ErrorKind};
use core::fmt;

/// A one-line description of what is wrong with the arguments (exit code 2).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UsageError(pub String);

impl fmt::Display for UsageError {
    /// The message on one line: control characters of echoed arguments (e.g. a newline) are
    /// written escaped (`\n`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in self.0.chars() {
            if c.is_control() {
                write!(f, "{}", c.escape_default())?;
            } else {
                fmt::Write::write_char(f, c)?;
            }
        }
        Ok(())
    }
}

impl std::error::Error for UsageError {}

/// `Err(UsageError(msg))`.
pub(crate) fn err<T>(msg: impl Into<String>) -> Result<T, UsageError> {
    Err(UsageError(msg.into()))
}

impl UsageError {
    /// clap's error for the arguments `args` (after the program name) as one line, in clap's
    /// words (its rich format spreads one error over a message, a list, tips and a usage
    /// block): the message with any list of possible values in parentheses, clap's suggestion,
    /// and where to look (`try 'nanoservo SUB --help'`). The arguments echoed are taken from
    /// the error's context, so an argument holding a newline cannot break the line
    /// ([`UsageError`]'s `Display` escapes it).
    pub fn from_clap(e: &clap::Error, cmd: &clap::Command, args: &[String]) -> Self {
        let mut msg = message(e);
        for (kind, what) in [
            (ContextKind::SuggestedSubcommand, "subcommand"),
            (ContextKind::SuggestedArg, "argument"),
            (ContextKind::SuggestedValue, "value"),
        ] {
            if let Some(s) = strings(e, kind).first() {
                msg.push_str(&format!("; a similar {what} exists: '{s}'"));
            }
        }
        msg.push_str(&format!(
            " (try 'nanoservo{} --help')",
            command_path(cmd, args)
        ));
        Self(msg)
    }
}

/// ` design notch` for `nanoservo design notch --fs x`: the subcommands named by the
/// arguments (the levels above the leaf commands take no option with a value, so the first
/// argument that is not an option names the subcommand). Empty at the top level.
fn command_path(cmd: &clap::Command, args: &[String]) -> String {
    let mut path = String::new();
    let mut level = cmd;
    for a in args.iter().filter(|a| !a.starts_with('-')) {
        match level.find_subcommand(a) {
            Some(sub) if sub.get_name() != "help" => {
                path.push(' ');
                path.push_str(sub.get_name());
                level = sub;
            }
            _ => break,
        }
    }
    path
}

/// A string of the error's context.
fn string(e: &clap::Error, kind: ContextKind) -> Option<String> {
    match e.get(kind) {
        Some(ContextValue::String(s)) => Some(s.clone()),
        _ => None,
    }
}

/// The strings of the error's context (one or many).
fn strings(e: &clap::Error, kind: ContextKind) -> Vec<String> {
    match e.get(kind) {
        Some(ContextValue::String(s)) => vec![s.clone()],
        Some(ContextValue::Strings(v)) => v.clone(),
        _ => Vec::new(),
    }
}

/// `--name <VALUE>` → `--name`: the option as the user typed it.
fn option_name(arg: &str) -> &str {
    arg.split([' ', '=']).next().unwrap_or(arg)
}

/// `--float <FLOAT_TYPE>` → `float type`: what the value is, in words.
fn value_name(arg: &str) -> String {
    match (arg.find('<'), arg.find('>')) {
        (Some(i), Some(j)) if i < j => arg[i + 1..j].to_lowercase().replace('_', " "),
        _ => "value".to_string(),
    }
}

/// The message of clap's error in clap's words, on one line.
fn message(e: &clap::Error) -> String {
    let arg = string(e, ContextKind::InvalidArg);
    let value = string(e, ContextKind::InvalidValue);
    let listed = |kind, name| {
        let v = strings(e, kind);
        if v.is_empty() {
            String::new()
        } else {
            format!(" ({name}: {})", v.join(", "))
        }
    };
    match (e.kind(), arg, value) {
        (ErrorKind::InvalidValue, Some(a), Some(v)) if v.is_empty() => {
            format!("{} needs a value", option_name(&a))
        }
        (ErrorKind::InvalidValue, Some(a), Some(v)) => {
            // `--method: unknown method 'foh'`; a positional: `unknown reproduction 'nope'`
            let option = if a.starts_with('<') {
                String::new()
            } else {
                format!("{}: ", option_name(&a))
            };
            format!(
                "{option}unknown {} '{v}'{}",
                value_name(&a),
                listed(ContextKind::ValidValue, "possible values")
            )
        }
        (ErrorKind::ValueValidation, Some(a), Some(v)) => {
            let why = std::error::Error::source(&e)
                .map(|s| format!(": {s}"))
                .unwrap_or_default();
            format!("invalid value '{v}' for {}{why}", option_name(&a))
        }
        (ErrorKind::UnknownArgument, Some(a), _) => format!("unexpected argument '{a}'"),
        (ErrorKind::TooManyValues, Some(a), Some(v)) => {
            format!("unexpected value '{v}' for {}", option_name(&a))
        }
        (ErrorKind::NoEquals, Some(a), _) => format!("{a} needs '=' before its value"),
        (ErrorKind::ArgumentConflict, Some(a), _) => {
            let prior = strings(e, ContextKind::PriorArg);
            if prior.first() == Some(&a) {
                format!("option {} given more than once", option_name(&a))
            } else if prior.is_empty() {
                format!("{a} cannot be used with one of the other arguments")
            } else {
                format!("{a} cannot be used with {}", prior.join(", "))
            }
        }
        (ErrorKind::MissingRequiredArgument, _, _) => {
            format!("missing {}", strings(e, ContextKind::InvalidArg).join(", "))
        }
        _ => match (e.kind(), string(e, ContextKind::InvalidSubcommand)) {
            (ErrorKind::InvalidSubcommand, Some(s)) => format!("unknown command '{s}'"),
            (ErrorKind::MissingSubcommand, Some(s)) => format!(
                "'{s}' needs a subcommand{}",
                listed(ContextKind::ValidSubcommand, "one of")
            ),
            // clap's own first line for the rest (numbers of values, invalid UTF-8, ...)
            _ => e
                .render()
                .to_string()
                .lines()
                .next()
                .unwrap_or("bad command line")
                .trim_start_matches("error: ")
                .to_string(),
        },
    }
}
