//! A one-node Slurm cluster on this machine for the Slurm backend's tests:
//! Debian's munge and slurm packages, daemons started by hand (no systemd),
//! every file under `target/slurm/`, listening on 127.0.0.1 only.
//!
//! `cargo xtask slurm up` installs the packages when they are missing (as
//! root, with apt-get), writes the configuration, starts munged, slurmctld
//! and slurmd, and waits until the node is idle; `down` stops them by their
//! pid files. Clients find the cluster through `SLURM_CONF`.
//!
//! Two settings make the backend's harder paths testable in minutes: a
//! `MaxArraySize` of 10 (the 16-run smoke sweep goes out as two arrays) and a
//! credential lifetime of 5 s, Slurm's minimum (how long a requeued task
//! waits before it starts again; the default is 120 s), with both schedulers
//! looking every 2 s (their defaults: 60 s and 30 s).

use crate::{apt, found};
use anyhow::{bail, Context, Result};
use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const PACKAGES: [&str; 4] = ["munge", "slurmctld", "slurmd", "slurm-client"];

/// The cluster's folder.
pub fn dir(root: &Path) -> PathBuf {
    root.join("target/slurm")
}

/// slurm.conf of the cluster (what `SLURM_CONF` must point at).
pub fn conf(root: &Path) -> PathBuf {
    dir(root).join("slurm.conf")
}

fn run(program: &str, args: &[&str]) -> Result<String> {
    let out = Command::new(program).args(args).output().with_context(|| format!("cannot run {program}"))?;
    if !out.status.success() {
        bail!("`{program} {}` failed: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Installs the Debian packages once. Their install scripts try to start the
/// services: a policy-rc.d that exits 101 stops that (unless one is there).
fn install() -> Result<()> {
    if ["munged", "slurmctld", "slurmd", "sbatch"].iter().all(|p| found(p)) {
        return Ok(());
    }
    eprintln!("xtask: installing Debian's munge and Slurm for the Slurm backend's tests (once)");
    let policy = Path::new("/usr/sbin/policy-rc.d");
    let ours = !policy.exists();
    if ours {
        fs::write(policy, "#!/bin/sh\nexit 101\n").context("cannot write /usr/sbin/policy-rc.d (run as root)")?;
        fs::set_permissions(policy, fs::Permissions::from_mode(0o755))?;
    }
    let mut args = vec!["install", "-y", "-qq", "--no-install-recommends"];
    args.extend(PACKAGES);
    let installed = apt(&args)? || (apt(&["update", "-qq"])? && apt(&args)?);
    if ours {
        let _ = fs::remove_file(policy);
    }
    if !installed {
        bail!(
            "the Slurm tests need Debian's {} and `apt-get install` failed. Install them as root, then run `cargo xtask test` again.",
            PACKAGES.join(", ")
        );
    }
    Ok(())
}

fn short_hostname() -> Result<String> {
    Ok(run("hostname", &["-s"])?.trim().to_owned())
}

/// Makes the short host name resolve (Slurm looks its node up by name).
fn ensure_host_resolves(host: &str) -> Result<()> {
    if Command::new("getent").args(["hosts", host]).output().is_ok_and(|o| o.status.success()) {
        return Ok(());
    }
    let mut hosts = fs::read_to_string("/etc/hosts").unwrap_or_default();
    if !hosts.ends_with('\n') && !hosts.is_empty() {
        hosts.push('\n');
    }
    hosts.push_str(&format!("127.0.0.1 {host}\n"));
    fs::write("/etc/hosts", hosts).context("cannot add the host name to /etc/hosts (run as root)")
}

fn mem_mib() -> u64 {
    let meminfo = fs::read_to_string("/proc/meminfo").unwrap_or_default();
    let kib: u64 = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap_or(1 << 20);
    kib / 1024 * 9 / 10
}

fn pid(path: &Path) -> Option<i32> {
    fs::read_to_string(path).ok()?.trim().parse().ok()
}

fn alive(pid: i32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

/// Starts the cluster (after stopping one left running by an earlier call).
pub fn up(root: &Path) -> Result<()> {
    install()?;
    down(root);
    let d = dir(root);
    if d.exists() {
        fs::remove_dir_all(&d).with_context(|| format!("cannot clear {}", d.display()))?;
    }
    let munge = d.join("munge");
    for sub in ["state", "spool", "log"] {
        fs::create_dir_all(d.join(sub))?;
    }
    fs::create_dir_all(&munge)?;
    let host = short_hostname()?;
    ensure_host_resolves(&host)?;

    // munge: its own key, socket, pid and log, run as the munge user.
    let key = munge.join("munge.key");
    run("dd", &["if=/dev/urandom", &format!("of={}", key.display()), "bs=1024", "count=1", "status=none"])?;
    fs::set_permissions(&key, fs::Permissions::from_mode(0o400))?;
    fs::set_permissions(&munge, fs::Permissions::from_mode(0o711))?;
    run("chown", &["-R", "munge:munge", &munge.display().to_string()])?;
    let socket = munge.join("munge.socket");
    let munged = Command::new("runuser")
        .args(["-u", "munge", "--", "munged", "--force"])
        .arg(format!("--key-file={}", key.display()))
        .arg(format!("--socket={}", socket.display()))
        .arg(format!("--pid-file={}", munge.join("munged.pid").display()))
        .arg(format!("--log-file={}", munge.join("munged.log").display()))
        .arg(format!("--seed-file={}", munge.join("munged.seed").display()))
        .status()
        .context("cannot run munged")?;
    if !munged.success() {
        bail!("munged did not start; see {}", munge.join("munged.log").display());
    }

    let cpus = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let p = |name: &str| d.join(name).display().to_string();
    let conf_text = format!(
        "# A one-node cluster for rlsweep's tests (cargo xtask slurm up).\n\
ClusterName=rlsweep\n\
SlurmctldHost={host}(127.0.0.1)\n\
SlurmUser=root\n\
SlurmdUser=root\n\
AuthType=auth/munge\n\
CredType=cred/munge\n\
AuthInfo=socket={socket},cred_expire=5\n\
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny\n\
SlurmctldPort=16817\n\
SlurmdPort=16818\n\
StateSaveLocation={state}\n\
SlurmdSpoolDir={spool}\n\
SlurmctldPidFile={ctld_pid}\n\
SlurmdPidFile={slurmd_pid}\n\
SlurmctldLogFile={ctld_log}\n\
SlurmdLogFile={slurmd_log}\n\
ProctrackType=proctrack/linuxproc\n\
TaskPlugin=task/none\n\
JobAcctGatherType=jobacct_gather/none\n\
AccountingStorageType=accounting_storage/none\n\
SelectType=select/cons_tres\n\
SelectTypeParameters=CR_Core\n\
SchedulerType=sched/backfill\n\
SchedulerParameters=bf_interval=2,sched_interval=2\n\
MpiDefault=none\n\
ReturnToService=2\n\
MinJobAge=300\n\
MaxArraySize=10\n\
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} Sockets=1 CoresPerSocket={cpus} ThreadsPerCore=1 RealMemory={mem} State=UNKNOWN\n\
PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
        socket = socket.display(),
        state = p("state"),
        spool = p("spool"),
        ctld_pid = p("slurmctld.pid"),
        slurmd_pid = p("slurmd.pid"),
        ctld_log = p("log/slurmctld.log"),
        slurmd_log = p("log/slurmd.log"),
        mem = mem_mib(),
    );
    let conf = conf(root);
    fs::write(&conf, conf_text)?;
    let conf_s = conf.display().to_string();
    let started = run("date", &["+%Y-%m-%dT%H:%M:%S"])?.trim().to_owned();
    run("slurmctld", &["-f", &conf_s])?;
    run("slurmd", &["-f", &conf_s])?;

    // Wait until slurmd has checked in since this start and the node is idle.
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let node = Command::new("scontrol").args(["show", "node", &host]).env("SLURM_CONF", &conf).output();
        if let Ok(node) = node {
            let text = String::from_utf8_lossy(&node.stdout);
            let start = text.split_whitespace().find_map(|w| w.strip_prefix("SlurmdStartTime=")).unwrap_or("");
            let state = text.split_whitespace().find_map(|w| w.strip_prefix("State=")).unwrap_or("");
            if start >= started.as_str() && start != "None" && state.starts_with("IDLE") {
                eprintln!("xtask: Slurm is up (node {host}, {cpus} CPUs); SLURM_CONF={conf_s}");
                return Ok(());
            }
        }
        if Instant::now() > deadline {
            down(root);
            bail!("the test Slurm did not come up within 60 s; see the logs in {}", d.join("log").display());
        }
        std::thread::sleep(Duration::from_millis(300));
    }
}

/// Stops the daemons by their pid files (never by name). Idempotent.
pub fn down(root: &Path) {
    let d = dir(root);
    for file in ["slurmd.pid", "slurmctld.pid", "munge/munged.pid"] {
        let Some(pid) = pid(&d.join(file)) else { continue };
        if !alive(pid) {
            continue;
        }
        let _ = Command::new("kill").arg(pid.to_string()).status();
        let deadline = Instant::now() + Duration::from_secs(10);
        while alive(pid) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(100));
        }
        if alive(pid) {
            let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
        }
    }
}

/// Stops the cluster when dropped (so a failing test run still stops it).
pub struct Running<'a>(pub &'a Path);

impl Drop for Running<'_> {
    fn drop(&mut self) {
        down(self.0);
        eprintln!("xtask: Slurm stopped");
    }
}
