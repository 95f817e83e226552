//! The `meshseg` command line: `analyze`, `generate`, `validate`, `render`.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use rayon::prelude::*;

use meshseg::cli::{
    AnalyzeArgs, Cli, Command, GenerateArgs, Orient, ValidateArgs, check_extension,
    check_extensions, check_outputs, is_stdout, may_write, output_path, shown, threads_to_start,
    without_own_outputs, writable,
};
use meshseg::pipeline::Document;
use meshseg::{io, shapes, tables, validate};

/// A failure to report: the message goes to stderr after `error: `, and the process exits 1.
struct Failure(String);

/// Set when an output's reader stopped early (`--faces-csv /dev/stdout | head`): it has what it
/// wanted, so the run finishes its other outputs and then ends quietly with 141, as for its own
/// stdout.
static PIPE_CLOSED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether `e` is a closed pipe's, noting it for the exit status.
fn pipe_closed(e: &std::io::Error) -> bool {
    let closed = e.kind() == std::io::ErrorKind::BrokenPipe;
    if closed {
        PIPE_CLOSED.store(true, std::sync::atomic::Ordering::Relaxed);
    }
    closed
}

fn main() -> ExitCode {
    // Past a file size limit (`ulimit -f`), a write then fails as on a full disk, and its file
    // is taken away, where the signal's default action ended the process mid-file.
    #[cfg(unix)]
    // SAFETY: setting a signal's action to ignored, before any thread starts.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    let args = negative_values_joined(std::env::args_os());
    let cli = match Cli::try_parse_from(&args) {
        Ok(cli) => cli,
        Err(e) => {
            // `meshseg analyz x.obj --json`: the option is not what is wrong, the command is.
            let first = args.get(1).map(PathBuf::from);
            if e.kind() == clap::error::ErrorKind::UnknownArgument
                && let Some(msg) = unknown_command(first.as_slice())
            {
                usage_error("", msg);
            }
            if e.kind() == clap::error::ErrorKind::UnknownArgument
                && let Some((command, msg)) = dash_named_output(&args, &e)
            {
                usage_error(&command, msg);
            }
            // Help and the version go to stdout, whose failure (`--help > /dev/full`) clap's
            // own exit passes over.
            if !e.use_stderr() {
                let printed = e.print().and_then(|()| std::io::stdout().flush());
                return match printed {
                    Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::from(141),
                    Err(e) => {
                        say(format_args!("error: standard output: {e}"));
                        ExitCode::from(1)
                    }
                    Ok(()) => ExitCode::SUCCESS,
                };
            }
            e.exit()
        }
    };
    let one_thread = match start_threads(cli.command.is_some()) {
        Ok(pool) => pool,
        Err(Failure(msg)) => {
            say(format_args!("error: {msg}"));
            return ExitCode::from(1);
        }
    };
    let run = || match cli.command {
        Some(Command::Analyze(args)) => analyze(&args),
        Some(Command::Generate(args)) => generate(&args),
        Some(Command::Validate(args)) => run_validate(&args),
        #[cfg(feature = "render")]
        Some(Command::Render(args)) => render(&args),
        None => {
            if let Some(msg) = unknown_command(&cli.files) {
                usage_error("", msg);
            }
            // Reload and the watch read the file again: the viewer needs one.
            if cli.files.iter().any(|f| io::is_stdin(f)) {
                usage_error(
                    "",
                    "the viewer does not read standard input (-); save it to a file, or use \
                     `meshseg analyze -`"
                        .into(),
                );
            }
            viewer(cli.files)
        }
    };
    let result = match one_thread {
        Some(pool) => pool.install(run),
        None => run(),
    };
    match result {
        Ok(()) if PIPE_CLOSED.load(std::sync::atomic::Ordering::Relaxed) => ExitCode::from(141),
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure(msg)) => {
            say(format_args!("error: {msg}"));
            ExitCode::from(1)
        }
    }
}

/// The options whose values are numbers.
const NUMBER_OPTIONS: [&str; 10] = [
    "--tau",
    "--hk-eps-k",
    "--hk-eps-h",
    "--azimuth",
    "--elevation",
    "--range",
    "--faces",
    "--jitter",
    "--noise",
    "--seed",
];

/// The arguments with each option of [`NUMBER_OPTIONS`] that a negative number follows joined
/// to it (`--elevation -1e-3` as `--elevation=-1e-3`): clap takes a value that begins with `-`
/// for a number only in its plain spellings (`-1`, `-0.5`), and `-1e-3`, `-.5` or `-inf` for
/// options.
fn negative_values_joined(
    mut args: impl Iterator<Item = std::ffi::OsString>,
) -> Vec<std::ffi::OsString> {
    let mut out: Vec<std::ffi::OsString> = Vec::new();
    for arg in args.by_ref() {
        // After `--` every argument is a file.
        if arg == "--" {
            out.push(arg);
            break;
        }
        let number = arg
            .to_str()
            .is_some_and(|a| a.starts_with('-') && a.parse::<f64>().is_ok());
        // A size such as `-1x5`, to be told its range.
        let size = arg.to_str().is_some_and(|a| {
            a.strip_prefix('-')
                .is_some_and(|a| a.starts_with(|c: char| c.is_ascii_digit()))
        });
        match out.last_mut() {
            Some(option)
                if number && option.to_str().is_some_and(|o| NUMBER_OPTIONS.contains(&o))
                    || size && option == "--size" =>
            {
                option.push("=");
                option.push(&arg);
            }
            _ => out.push(arg),
        }
    }
    out.extend(args);
    out
}

/// The message for an output path that begins with `-` (`--faces-csv -x.csv`), which clap
/// takes for options, with the subcommand it belongs to: clap's tip, `-- -x`, makes it a FILE.
fn dash_named_output(args: &[std::ffi::OsString], e: &clap::Error) -> Option<(String, String)> {
    use clap::CommandFactory;
    let clap::error::ContextValue::String(unknown) = e.get(clap::error::ContextKind::InvalidArg)?
    else {
        return None;
    };
    let command = args.get(1)?.to_str()?;
    let cli = Cli::command();
    let sub = cli.find_subcommand(command)?;
    let at = args
        .iter()
        .position(|a| a.to_str().is_some_and(|a| a.starts_with(unknown.as_str())))?;
    let (option, value) = (args.get(at.checked_sub(1)?)?.to_str()?, args[at].to_str()?);
    let takes_path = sub.get_arguments().any(|a| {
        a.get_long()
            .is_some_and(|l| option.strip_prefix("--") == Some(l))
            && a.get_value_names()
                .is_some_and(|v| v.iter().any(|n| n == "PATH" || n == "PNG"))
    });
    takes_path.then(|| {
        (
            sub.get_name().to_string(),
            format!(
                "'{value}' after {option} is read as options; a file whose name begins with '-' \
                 is written {option}={value} or {option} ./{value}"
            ),
        )
    })
}

/// Writes a line to stderr. One that cannot be written (full, closed) is no reason to fail, nor
/// to panic as `eprintln!` would.
fn say(line: std::fmt::Arguments) {
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// The message for a first FILE that is a bare word naming nothing (`meshseg analyz x.obj`): a
/// misspelt command, which would otherwise open the viewer on a file of that name.
fn unknown_command(files: &[PathBuf]) -> Option<String> {
    let first = files.first()?;
    let bare = first.extension().is_none() && first.components().count() == 1;
    let option = first.to_string_lossy().starts_with('-');
    if !bare || option || first.exists() {
        return None;
    }
    use clap::CommandFactory;
    let cli = Cli::command();
    // A command, or its alias (`analyse`), with a bad option after it.
    if first
        .to_str()
        .is_some_and(|f| cli.find_subcommand(f).is_some())
    {
        return None;
    }
    let commands: Vec<String> = cli
        .get_subcommands()
        .map(|c| c.get_name().to_string())
        .collect();
    Some(format!(
        "'{}' is neither a file nor a command ({})",
        first.display(),
        commands.join(", ")
    ))
}

/// Opens the viewer (built with the `viewer` feature), or prints the help without it.
#[cfg(feature = "viewer")]
fn viewer(files: Vec<PathBuf>) -> Result<(), Failure> {
    // Said plainly, before winit says it with the path of its source file.
    let unset = |name| std::env::var_os(name).is_none_or(|v| v.is_empty());
    if cfg!(all(unix, not(target_os = "macos")))
        && ["DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"]
            .into_iter()
            .all(unset)
    {
        return Err(Failure(
            "the viewer needs a display, and none is set (DISPLAY, WAYLAND_DISPLAY); \
             `meshseg analyze` and `meshseg render` run without one"
                .into(),
        ));
    }
    meshseg::app::run(files).map_err(|e| Failure(format!("the viewer could not start: {e}")))
}

#[cfg(not(feature = "viewer"))]
fn viewer(files: Vec<PathBuf>) -> Result<(), Failure> {
    if let Some(f) = files.first() {
        return Err(Failure(format!(
            "{}: this build has no viewer (feature `viewer`); try `meshseg analyze`",
            f.display()
        )));
    }
    use clap::CommandFactory;
    let help = Cli::command().render_long_help().to_string();
    print_stdout(&help)
}

/// Large inputs are mapped (see [`io::load`]): one that another program truncates meanwhile
/// faults (SIGBUS) on the next read past its new end, which would end the process without a
/// word. The handler says what happened, naming the file where the fault's address is in one
/// ([`io::mapped`]: in a batch, any of several; on Linux, which gives the address), and exits
/// 1, as for any bad input.
#[cfg(unix)]
fn report_shrinking_inputs() {
    use std::sync::atomic::{AtomicBool, Ordering};
    /// Set by the first handler: threads reading the map fault together, and their lines
    /// came out interleaved.
    static SAYING: AtomicBool = AtomicBool::new(false);
    extern "C" fn on_bus(_: libc::c_int, info: *mut libc::siginfo_t, _: *mut libc::c_void) {
        const WHY: &[u8] = b"shrank while it was read (another program wrote it meanwhile); \
            run again once it is written\n";
        // SAFETY: pause(2), write(2), _exit(2) and the system calls that take the outputs
        // away are async-signal-safe; the kernel passes the fault's siginfo; name_at reads
        // atomics alone, and gives a name that stays while the read that faulted has not
        // returned.
        unsafe {
            if SAYING.swap(true, Ordering::AcqRel) {
                // Another thread's handler says it, and ends the process.
                loop {
                    libc::pause();
                }
            }
            #[cfg(target_os = "linux")]
            let addr = info.as_ref().map_or(0, |i| i.si_addr() as usize);
            #[cfg(not(target_os = "linux"))]
            let addr = {
                let _ = info;
                0
            };
            let (name, sep): (&[u8], &[u8]) = match meshseg::io::mapped::name_at(addr) {
                Some((name, len)) => (std::slice::from_raw_parts(name, len), b": "),
                None => (b"an input file", b" "),
            };
            // One line, in one write.
            let mut line = [0u8; 4096];
            let room = line.len() - 7 - sep.len() - WHY.len();
            let mut at = 0;
            for part in [b"error: ", &name[..name.len().min(room)], sep, WHY] {
                line[at..at + part.len()].copy_from_slice(part);
                at += part.len();
            }
            libc::write(2, line.as_ptr().cast(), at);
            // Its outputs written so far would be left cut off.
            meshseg::io::discard_all_being_written();
            libc::_exit(1);
        }
    }
    // SAFETY: the handler calls only async-signal-safe functions; the struct is zeroed, then
    // given the handler, its flag and an empty mask.
    unsafe {
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = on_bus as *const () as libc::sighandler_t;
        action.sa_flags = libc::SA_SIGINFO;
        libc::sigemptyset(&mut action.sa_mask);
        libc::sigaction(libc::SIGBUS, &action, std::ptr::null_mut());
    }
}

#[cfg(not(unix))]
fn report_shrinking_inputs() {}

/// Starts the parallel stages' threads, one a core (or `RAYON_NUM_THREADS`). Where they cannot
/// all be had (an address-space limit, `ulimit -v`, on a machine of many cores: each takes its
/// stack and an allocator arena), a command runs in a pool of one thread, returned to run it
/// in: rayon's own start panicked at the first parallel loop. The viewer, whose jobs run on
/// threads of their own outside any such pool, then does not start (`command`: not the
/// viewer).
fn start_threads(command: bool) -> Result<Option<rayon::ThreadPool>, Failure> {
    let Err(e) = threads_that_fit().build_global() else {
        return Ok(None);
    };
    let cannot = |e: rayon::ThreadPoolBuildError| {
        Failure(format!(
            "cannot start threads: {e}; set RAYON_NUM_THREADS lower, or raise the \
             address-space limit (ulimit -v)"
        ))
    };
    if !command {
        return Err(cannot(e));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .use_current_thread()
        .build();
    pool.map(Some).map_err(cannot)
}

/// Rayon's pool as asked for, or of fewer threads ([`threads_to_start`]).
fn threads_that_fit() -> rayon::ThreadPoolBuilder {
    let asked = std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|n| n.parse::<usize>().ok());
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let builder = rayon::ThreadPoolBuilder::new();
    match threads_to_start(asked, cores, io::address_space_left()) {
        Some(n) => builder.num_threads(n),
        None => builder,
    }
}

/// Creates `path` (standard output for `-`) and runs `write` on a buffered writer to it,
/// naming the output in any error; a file whose write failed is taken away again.
fn write_file(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Failure> {
    let written = if is_stdout(path) {
        let mut w = BufWriter::new(std::io::stdout().lock());
        write(&mut w).and_then(|()| w.flush())
    } else {
        io::write_or_remove(path, |w| write(w))
    };
    match written {
        Err(e) if pipe_closed(&e) => Ok(()),
        Err(e) => Err(Failure(format!("{}: {e}", shown(path)))),
        Ok(()) => Ok(()),
    }
}

/// Refuses to write binary output `name` to standard output where that is a terminal, which
/// would show it as garbage and might be left in a strange state.
fn binary_to_terminal(name: &str, path: &Path) -> Result<(), String> {
    use std::io::IsTerminal;
    if is_stdout(path) {
        if std::io::stdout().is_terminal() {
            return Err(format!(
                "{name} -: standard output is a terminal; redirect it (> file) or name a file"
            ));
        }
        return Ok(());
    }
    // A terminal named as a file (`/dev/stdout` of a shell, `/dev/tty`), told by its device
    // number rather than by opening it, which has effects of its own on some devices (a
    // watchdog's starts its timer): virtual consoles and serial lines, /dev/tty and the
    // console, pseudo-terminals, USB serial lines (ttyACM, ttyUSB) and the low-density serial
    // ports of boards (ttyAMA).
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::fs::{FileTypeExt, MetadataExt};
        let terminal = std::fs::metadata(path).is_ok_and(|m| {
            m.file_type().is_char_device()
                && matches!(libc::major(m.rdev()), 4 | 5 | 136..=143 | 166 | 188 | 204)
        });
        if terminal {
            return Err(format!(
                "{name} {}: is a terminal; redirect standard output (> file) or name a file",
                path.display()
            ));
        }
    }
    Ok(())
}

/// Loads and analyses `file` as `args` say, turned as `--orient` asks; a facet that dropping
/// would get past is named with the option that does. `batch`: one of several files, read
/// rather than mapped, so that one another program truncates meanwhile fails alone (a mapped
/// one faults, which ends the run).
fn open(
    file: &Path,
    args: &meshseg::cli::AnalysisArgs,
    reported: bool,
    batch: bool,
) -> Result<Document, Failure> {
    let flip = args.orient == Orient::Flip;
    let options = io::LoadOptions {
        copy: batch,
        ..args.load_options()
    };
    let settings = args.settings();
    let mut doc =
        Document::open_oriented(file, options, settings, args.tau, flip).map_err(|e| {
            let hint = match (e.collapsed_facet, reported) {
                (true, true) => {
                    "\nhint: --drop-collapsed leaves such faces out (the report \
                                 counts them)"
                }
                (true, false) => "\nhint: --drop-collapsed leaves such faces out",
                (false, _) => "",
            };
            Failure(format!("{e}{hint}"))
        })?;
    doc.set_hk_thresholds([args.hk_eps_k, args.hk_eps_h]);
    // Only the analysis tells whether a mesh is inside out; then it is analysed again, turned.
    if args.orient == Orient::Outward && doc.report.inside_out() {
        return Ok(doc.flipped());
    }
    Ok(doc)
}

/// Stops with a usage error (exit 2) of subcommand `name` (of the whole command where no
/// subcommand has that name).
fn usage_error(name: &str, msg: String) -> ! {
    use clap::CommandFactory;
    let mut cli = Cli::command();
    cli.build();
    let kind = clap::error::ErrorKind::ArgumentConflict;
    match cli.find_subcommand_mut(name) {
        Some(sub) => sub.error(kind, msg).exit(),
        None => cli.error(kind, msg).exit(),
    }
}

/// Files smaller than this are analysed side by side, as many at a time as there are threads:
/// on its own a small mesh keeps two cores busy only a third more than one (20k faces: 1.33
/// times as fast on two threads), and a batch of them is mostly such meshes. Not glTF, whose
/// compressed streams put a million faces in half a megabyte.
const SIDE_BY_SIDE_BYTES: u64 = 4 << 20;

/// How `each_file` runs the files and sets their outputs apart.
struct Batch<'a> {
    /// "analysed", "drawn": for the message that counts failed files.
    what: &'a str,
    /// Small files may run side by side (their outputs still come in order).
    side_by_side: bool,
    /// Printed between two files' outputs.
    separator: &'a str,
}

/// Runs `run` on each file (`true` for the last) and prints what it returns, in the files'
/// order, `batch.separator` between them. With several files, one that fails (or a folder
/// that gave none) is named on stderr, and on stdout with what `failed` makes of its message,
/// if anything; the rest still run, and the run then fails as a whole, counting them. A
/// failure to print ends the run.
fn each_file(
    files: &[Result<PathBuf, io::FolderError>],
    batch: Batch,
    run: impl Fn(&Path, bool) -> Result<String, Failure> + Sync,
    failed_line: impl Fn(&Path, &str) -> Option<String>,
) -> Result<(), Failure> {
    let last = files.len().saturating_sub(1);
    let small = |f: &Result<PathBuf, io::FolderError>| {
        let Ok(f) = f else { return false };
        let gltf = matches!(
            io::Format::from_path(f),
            Some(io::Format::Gltf | io::Format::Glb)
        );
        batch.side_by_side
            && !gltf
            && std::fs::metadata(f).is_ok_and(|m| m.len() < SIDE_BY_SIDE_BYTES)
    };
    let window = rayon::current_num_threads().max(1);
    let (mut failed, mut printed, mut start) = (0, false, 0);
    while start < files.len() {
        // A run of small files, at most a window of them, or one file of any size.
        let mut end = start + 1;
        if small(&files[start]) {
            while end < files.len() && end - start < window && small(&files[end]) {
                end += 1;
            }
        }
        let results: Vec<Result<String, Failure>> = files[start..end]
            .par_iter()
            .enumerate()
            .map(|(k, file)| match file {
                Ok(file) => run(file, start + k == last),
                Err(e) => Err(Failure(e.message.clone())),
            })
            .collect();
        for (file, result) in files[start..end].iter().zip(results) {
            let file = file.as_ref().unwrap_or_else(|e| &e.folder);
            match result {
                Ok(out) => {
                    if printed {
                        print_stdout(batch.separator)?;
                    }
                    print_stdout(&out)?;
                    printed = true;
                }
                Err(Failure(msg)) if last > 0 => {
                    say(format_args!("error: {msg}"));
                    if let Some(line) = failed_line(file, &msg) {
                        print_stdout(&line)?;
                    }
                    failed += 1;
                }
                Err(f) => return Err(f),
            }
        }
        start = end;
    }
    let what = batch.what;
    match failed {
        0 => Ok(()),
        n => Err(Failure(format!(
            "{n} of {} files could not be {what}",
            files.len()
        ))),
    }
}

/// Refuses standard input (`-`) beside other files: it is read once, and alone.
fn stdin_alone(command: &str, files: &[PathBuf]) {
    if files.len() > 1 && files.iter().any(|f| io::is_stdin(f)) {
        usage_error(
            command,
            "- (standard input) is read alone: name no other file with it".into(),
        );
    }
}

fn analyze(args: &AnalyzeArgs) -> Result<(), Failure> {
    stdin_alone("analyze", &args.files);
    report_shrinking_inputs();
    let listed = io::expand_folders(&args.files);
    let (files, own) = without_own_outputs(&args.files, listed, &args.outputs());
    // Each output named for its format, or for none.
    let named = args.outputs().into_iter().try_for_each(|(name, path)| {
        let written = if name == "--segmented-ply" {
            "ply"
        } else {
            "csv"
        };
        path.map_or(Ok(()), |p| check_extensions(name, p, &files, written))
    });
    // `-` takes standard output from the report: the JSON would have nowhere to go.
    let to_stdout = args
        .outputs()
        .into_iter()
        .find_map(|(name, p)| p.filter(|p| is_stdout(p)).map(|_| name));
    let json_too = match to_stdout {
        Some(name) if args.json => Err(format!(
            "{name} - and --json: standard output takes one of them; name a file for the other"
        )),
        _ => Ok(()),
    };
    let ply = args.segmented_ply.as_deref();
    let terminal = ply.map_or(Ok(()), |p| binary_to_terminal("--segmented-ply", p));
    let checked = check_outputs(&files, &args.outputs(), true);
    if let Err(msg) = checked.and(named).and(json_too).and(terminal) {
        usage_error("analyze", msg);
    }
    // Said once the command is known to run.
    if let [first, ..] = own.as_slice() {
        let (file, option, of) = (first.file.display(), first.option, first.of.display());
        let note = match own.len() {
            1 => format!("note: left out {file}, which this run writes ({option} of {of})"),
            n => format!(
                "note: left out {n} files of the folders, which this run writes; the first: \
                 {file} ({option} of {of})"
            ),
        };
        say(format_args!("{note}"));
    }
    // In JSON Lines every file has its line: a failed one gives its error there too.
    let failed_line = |file: &Path, msg: &str| {
        let line = serde_json::json!({"file": file.display().to_string(), "error": msg});
        args.json.then(|| format!("{line}\n"))
    };
    let batch = Batch {
        what: "analysed",
        side_by_side: true,
        // Readable reports are set apart by a blank line; JSON objects are a line each.
        separator: if args.json { "" } else { "\n" },
    };
    let several = files.len() > 1;
    let run = |file: &Path, last| analyze_file(file, args, last, several);
    each_file(&files, batch, run, failed_line)
}

/// Analyses one file, writes its tables, and returns its report; `last` says the process ends
/// after it, so its memory need not be handed back; `batch`: it is one of several.
fn analyze_file(
    file: &Path,
    args: &AnalyzeArgs,
    last: bool,
    batch: bool,
) -> Result<String, Failure> {
    let doc = open(file, &args.analysis, true, batch)?;
    // The tables and the PLY go to their files side by side: writing hundreds of MB is the
    // kernel's work as much as the formatting is ours. Every failure is reported, in the
    // options' order (one full disk fails them all).
    type Table = fn(&Document, &mut dyn Write) -> std::io::Result<()>;
    let tables: [Table; 5] = [
        |d, mut w| tables::write_faces_csv(d, &mut w),
        |d, mut w| tables::write_edges_csv(d, &mut w),
        |d, mut w| tables::write_vertices_csv(d, &mut w),
        |d, mut w| tables::write_patches_csv(d, &mut w),
        |d, mut w| {
            let s = &d.segmentation;
            io::write_segmented_ply(&d.loaded.mesh, &s.classes, &s.patch_of_face, &mut w)
        },
    ];
    let outputs: Vec<(PathBuf, Table)> = args
        .outputs()
        .into_iter()
        .zip(tables)
        .filter_map(|((_, path), table)| path.map(|p| (output_path(p, file), table)))
        .collect();
    let results: Vec<Result<(), Failure>> = outputs
        .par_iter()
        .map(|(path, table)| write_file(path, |w| table(&doc, w)))
        .collect();
    let failures: Vec<String> = results
        .into_iter()
        .filter_map(|r| r.err().map(|f| f.0))
        .collect();
    if !failures.is_empty() {
        return Err(Failure(failures.join("; ")));
    }
    let out = if outputs.iter().any(|(path, _)| is_stdout(path)) {
        String::new()
    } else if args.json {
        format!("{}\n", tables::json_summary(&doc))
    } else {
        tables::text_report(&doc)
    };
    if last {
        // The process ends soon: handing hundreds of MiB back page by page would only delay it.
        std::mem::forget(doc);
    }
    Ok(out)
}

/// Prints `s`. A reader that stops early (`meshseg analyze dir/ --json | head -1`) has what it
/// wanted: the run then ends quietly, with the status of a process that SIGPIPE ended (141), as
/// `cat` and `grep` do.
fn print_stdout(s: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    out.write_all(s.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(141);
            }
            Failure(format!("standard output: {e}"))
        })
}

fn generate(args: &GenerateArgs) -> Result<(), Failure> {
    let opts = shapes::GenerateOptions {
        faces: args.faces,
        jitter: args.jitter,
        noise: args.noise,
        seed: args.seed,
    };
    let written = check_extension("--out", &args.out, "obj");
    let named = match is_stdout(&args.out) {
        true => Ok(true),
        false => writable("--out", &args.out).and_then(|file| {
            if file {
                may_write("--out", &args.out)?;
            }
            Ok(file)
        }),
    };
    if let Err(msg) = written.and(named) {
        usage_error("generate", msg);
    }
    // A generated face takes at least 28 bytes (its corners, its share of the positions), 12
    // more with noise (its share of the normals the noise moves along) and 10 more as quads
    // (the quads' corners, made beside the triangles'): a count past what the process can have
    // is said so, not aborted on.
    let per_face = 28 + if args.noise > 0.0 { 12 } else { 0 } + if args.quads { 10 } else { 0 };
    let least = (args.faces as u64).saturating_mul(per_face);
    if let Some((need, free)) = io::short_of_memory(least) {
        return Err(Failure(format!(
            "--faces {}: the mesh takes at least {need}, more than the {free} this \
             process can have",
            args.faces
        )));
    }
    let mut mesh = shapes::generate(args.shape, &opts);
    if args.quads {
        mesh = shapes::pair_into_quads(mesh);
    }
    write_file(&args.out, |mut w| io::write_obj(&mesh, &mut w))?;
    if PIPE_CLOSED.load(std::sync::atomic::Ordering::Relaxed) {
        return Ok(());
    }
    say(format_args!(
        "wrote {} ({} vertices, {} faces)",
        shown(&args.out),
        mesh.vertex_count(),
        mesh.face_count()
    ));
    Ok(())
}

fn run_validate(args: &ValidateArgs) -> Result<(), Failure> {
    let rows = validate::table(&validate::RESOLUTIONS);
    let out = if args.json {
        serde_json::to_string_pretty(&rows).map_err(|e| Failure(e.to_string()))? + "\n"
    } else {
        format!(
            "{}\nFaces whose class changes when the coordinates are rounded to f32:\n\n{}\n\
             Error of the curvatures at the vertices (median / mean), in percent of the largest \
             exact value:\n\n{}",
            validate::markdown(&rows),
            validate::precision_markdown(&rows),
            validate::curvature_markdown(&rows)
        )
    };
    print_stdout(&out)
}

#[cfg(feature = "render")]
fn render(args: &meshseg::cli::RenderArgs) -> Result<(), Failure> {
    use meshseg::render::{self, Offscreen};

    stdin_alone("render", &args.files);
    report_shrinking_inputs();
    let files = io::expand_folders(&args.files);
    let png = check_extensions("--out", &args.out, &files, "png");
    let terminal = binary_to_terminal("--out", &args.out);
    let checked = check_outputs(&files, &[("--out", Some(&args.out))], false);
    if let Err(msg) = checked.and(png).and(terminal) {
        usage_error("render", msg);
    }
    // A range that colours nothing is a mistake in the command, not a choice.
    if args.range.is_some() && !args.color.is_map() {
        usage_error(
            "render",
            format!(
                "--range sets the half-range of a colour map: --color face-curvature, \
                 vertex-curvature, hk-gaussian or hk-mean, not {}",
                args.color.name()
            ),
        );
    }
    // A lone folder that gave no file says so before any adapter is looked for.
    if let [Err(e)] = files.as_slice() {
        return Err(Failure(e.message.clone()));
    }
    // One device and pipeline for every file.
    let gpu = render::Gpu::headless().map_err(|e| Failure(e.to_string()))?;
    let renderer = render::Renderer::new(
        &gpu.device,
        Offscreen::FORMAT,
        gpu.msaa_samples(Offscreen::FORMAT),
    );
    let several = files.len() > 1;
    let run =
        |file: &Path, _| render_file(file, args, several, &gpu, &renderer).map(|()| String::new());
    // One GPU draws the files one after another.
    let batch = Batch {
        what: "drawn",
        side_by_side: false,
        separator: "",
    };
    each_file(&files, batch, run, |_, _| None)
}

/// Analyses `file` and draws it into the PNG `args.out` names for it; `batch`: it is one of
/// several.
#[cfg(feature = "render")]
fn render_file(
    file: &Path,
    args: &meshseg::cli::RenderArgs,
    batch: bool,
    gpu: &meshseg::render::Gpu,
    renderer: &meshseg::render::Renderer,
) -> Result<(), Failure> {
    use meshseg::render::{self, DrawSettings, EdgeColouring, Offscreen, Shot};

    let doc = open(file, &args.analysis, false, batch)?;
    let fail = |e: render::RenderError| Failure(format!("{}: {e}", file.display()));
    // A picture of the background alone, written as if it showed the mesh, would mislead.
    let edges = args.wireframe || args.edge_signs;
    if doc.report.degenerate_faces == doc.report.faces
        && !edges
        && !meshseg::analysis::face::any_face_covers_area(&doc.loaded.mesh)
    {
        return Err(Failure(format!(
            "{}: every face is degenerate (no area): nothing to draw but the edges (--wireframe)",
            file.display()
        )));
    }
    // Nor do edges of no length: faces whose corners are all at one place.
    let p = doc.loaded.mesh.positions();
    if edges
        && doc
            .loaded
            .mesh
            .faces()
            .all(|f| f.iter().all(|&v| p[v as usize] == p[f[0] as usize]))
    {
        return Err(Failure(format!(
            "{}: every face has its corners at one point: nothing to draw, not even edges",
            file.display()
        )));
    }
    let out = output_path(&args.out, file);
    let scene = render::Scene::new(
        gpu.dq(),
        renderer,
        &doc.loaded.mesh,
        &doc.topology,
        &doc.analysis,
    )
    .map_err(fail)?;
    let a = &doc.analysis;
    scene.set_face_values(
        &gpu.queue,
        &scene.face_values(
            args.color,
            &doc.segmentation.classes,
            &doc.hk_classes,
            a,
            (&doc.topology, &doc.segmentation.patch_of_face),
        ),
    );
    let draw = DrawSettings {
        shading: args.shading,
        colour: args.color,
        range: args
            .range
            .or_else(|| {
                args.color
                    .values(a)
                    .and_then(render::colormap::robust_range)
            })
            .unwrap_or(1.0),
        tau: doc.segmentation.tau,
        wireframe: edges,
        edge_colouring: if args.edge_signs {
            EdgeColouring::Sign
        } else {
            EdgeColouring::Plain
        },
        ..DrawSettings::default()
    };
    let (w, h) = args.size;
    let target = Offscreen::new(gpu.dq(), w, h, renderer.sample_count()).map_err(fail)?;
    let mut camera = scene.fitted_camera(target.aspect());
    camera.up_axis = args.up;
    camera.azimuth = args.azimuth;
    camera.elevation = args.elevation;
    let shot = Shot {
        renderer,
        scene: &scene,
        camera: &camera,
        settings: &draw,
    };
    let image = target.render(gpu.dq(), &shot).map_err(fail)?;
    // Nor one of a mesh that covers no pixel from this view, a flat one seen edge-on: where the
    // picture is of one colour, the face ids tell whether any face was drawn.
    if image.is_uniform() && !target.covers_any(gpu.dq(), &shot).map_err(fail)? {
        let or = if edges {
            ""
        } else {
            ", or draw the edges (--wireframe)"
        };
        return Err(Failure(format!(
            "{}: no face covers a pixel from this view (a flat mesh seen edge-on, or a picture \
             too small to meet a face): choose another --azimuth or --elevation, or a larger \
             --size{or}",
            file.display()
        )));
    }
    let written = if is_stdout(&out) {
        let mut stdout = std::io::stdout().lock();
        image
            .write_png_to(&mut stdout)
            .and_then(|()| stdout.flush())
    } else {
        image.write_png(&out)
    };
    match written {
        Err(e) if pipe_closed(&e) => return Ok(()),
        Err(e) => return Err(Failure(format!("{}: {e}", shown(&out)))),
        Ok(()) => {}
    }
    say(format_args!(
        "wrote {} ({w}x{h}, {} shading, {} colours, {} on {:?})",
        shown(&out),
        args.shading,
        args.color,
        gpu.info.name,
        gpu.info.backend
    ));
    Ok(())
}
