"""The cluster over TLS: a loopback scheduler and one worker that require encryption, with a
CA and certificates made here, stand in for a cluster reachable by others.

One cluster for the module, tiny images (32x24, 4 spp); the TLS flags' checks need none.
"""

from __future__ import annotations

import datetime
import ipaddress
import subprocess
import sys
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")
pytest.importorskip("cryptography")

from cryptography import x509  # noqa: E402
from cryptography.hazmat.primitives import hashes, serialization  # noqa: E402
from cryptography.hazmat.primitives.asymmetric import ec  # noqa: E402
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID  # noqa: E402
from distributed.security import Security  # noqa: E402

from holorender.app import cluster  # noqa: E402
from holorender.app.stills import render_batch  # noqa: E402
from holorender.app.turntable import turntable  # noqa: E402
from holorender.cli import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PALM = ROOT / "scenes" / "palm.scf"
ATOMS = ROOT / "scenes" / "atoms.scf"
TINY = ["--width", "32", "--height", "24", "--spp", "4", "--quiet"]
COMMANDS = {"render": lambda out: ["render", str(PALM), "-o", str(out / "a.png"), *TINY],
            "turntable": lambda out: ["turntable", str(PALM), "--frames", "2", "--out",
                                      str(out / "frames"), *TINY]}


# --------------------------------------------------------------------------- certificates
def make_ca_and_cert(folder: Path, name: str, passphrase: bytes | None = None) -> cluster.TLS:
    """A CA of its own, and a certificate it signed for 127.0.0.1 and localhost, usable by
    servers and clients alike (the scheduler, the worker and the client here): PEM files
    ``folder/name-{ca,cert,key}.pem``, the key encrypted with ``passphrase`` if given."""
    now = datetime.datetime.now(datetime.timezone.utc)
    ca_key, key = ec.generate_private_key(ec.SECP256R1()), ec.generate_private_key(ec.SECP256R1())
    ca_name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, f"{name} test CA")])

    def signed(subject, public_key, extensions):
        builder = (x509.CertificateBuilder().subject_name(subject).issuer_name(ca_name)
                   .public_key(public_key).serial_number(x509.random_serial_number())
                   .not_valid_before(now - datetime.timedelta(minutes=5))
                   .not_valid_after(now + datetime.timedelta(days=1)))
        for extension, critical in extensions:
            builder = builder.add_extension(extension, critical=critical)
        return builder.sign(ca_key, hashes.SHA256())

    ca = signed(ca_name, ca_key.public_key(), [
        (x509.BasicConstraints(ca=True, path_length=0), True),
        (x509.KeyUsage(digital_signature=False, content_commitment=False,
                       key_encipherment=False, data_encipherment=False, key_agreement=False,
                       key_cert_sign=True, crl_sign=True, encipher_only=False,
                       decipher_only=False), True),
        (x509.SubjectKeyIdentifier.from_public_key(ca_key.public_key()), False)])
    cert = signed(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "localhost")]),
                  key.public_key(), [
        (x509.SubjectAlternativeName([x509.DNSName("localhost"),
                                      x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]), False),
        (x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH,
                                ExtendedKeyUsageOID.CLIENT_AUTH]), False),
        (x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()), False)])
    files = cluster.TLS(folder / f"{name}-ca.pem", folder / f"{name}-cert.pem",
                        folder / f"{name}-key.pem")
    files.ca_file.write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    files.cert.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    files.key.write_bytes(key.private_bytes(
        serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
        serialization.BestAvailableEncryption(passphrase) if passphrase else
        serialization.NoEncryption()))
    return files


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    """The cluster's CA and certificate, and a stranger's (another CA)."""
    folder = tmp_path_factory.mktemp("certs")
    return {"cluster": make_ca_and_cert(folder, "cluster"),
            "stranger": make_ca_and_cert(folder, "stranger"),
            "locked": make_ca_and_cert(folder, "locked", passphrase=b"secret")}


def tls_flags(files: cluster.TLS) -> list[str]:
    return ["--tls-ca-file", str(files.ca_file), "--tls-cert", str(files.cert),
            "--tls-key", str(files.key)]


@pytest.fixture(scope="module")
def tls_cluster(certs):
    mine = certs["cluster"]
    security = Security(
        tls_ca_file=str(mine.ca_file), require_encryption=True,
        tls_scheduler_cert=str(mine.cert), tls_scheduler_key=str(mine.key),
        tls_worker_cert=str(mine.cert), tls_worker_key=str(mine.key),
        tls_client_cert=str(mine.cert), tls_client_key=str(mine.key))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", protocol="tls://", security=security,
                                  dashboard_address=None) as c:
        assert c.scheduler_address.startswith("tls://127.0.0.1:")
        yield c


def one_line(err: str) -> str:
    err = err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("holorender: error: "), err
    return err


# --------------------------------------------------------------------------- work over TLS
def test_a_still_through_tls_is_the_local_render(tls_cluster, certs, tmp_path):
    remote, local = tmp_path / "remote.exr", tmp_path / "local.exr"
    args = ["render", str(PALM), *TINY]
    assert main([*args, "-o", str(remote), "--scheduler", tls_cluster.scheduler_address,
                 *tls_flags(certs["cluster"])]) == 0
    assert main([*args, "-o", str(local)]) == 0
    assert remote.read_bytes() == local.read_bytes()


def test_frames_and_a_batch_through_tls_from_python_are_the_local_ones(tls_cluster, certs,
                                                                      tmp_path):
    over_tls = dict(scheduler=tls_cluster.scheduler_address, tls=certs["cluster"])
    tiny = dict(width=32, height=24, spp=4)
    run = turntable(PALM, tmp_path / "remote", frames=2, progress=False, **over_tls, **tiny)
    assert sorted(run.rendered) == [0, 1]
    turntable(PALM, tmp_path / "local", frames=2, progress=False, **tiny)
    for name in ("frame_0000.png", "frame_0001.png"):
        assert (tmp_path / "remote" / name).read_bytes() == \
            (tmp_path / "local" / name).read_bytes(), name
    batch = render_batch([PALM, ATOMS], out_dir=tmp_path / "stills", progress=False,
                         **over_tls, **tiny)
    assert not batch.failed and len(batch.saved) == 2
    render_batch([PALM, ATOMS], out_dir=tmp_path / "here", progress=False, **tiny)
    for name in ("palm.png", "atoms.png"):
        assert (tmp_path / "stills" / name).read_bytes() == \
            (tmp_path / "here" / name).read_bytes(), name


# --------------------------------------------------------------------------- refused
def test_a_client_without_the_certificates_is_refused_in_one_line(tls_cluster, tmp_path):
    # a command of its own: its stderr is all the user sees (the scheduler's log is here)
    plain = tls_cluster.scheduler_address.replace("tls://", "tcp://")
    code = ("import sys; from holorender.app import cluster; from holorender.cli import main; "
            "cluster.CONNECT_TIMEOUT = 5.0; sys.exit(main(%r))"
            % ["render", str(PALM), "-o", str(tmp_path / "a.png"), *TINY, "--scheduler", plain])
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2, done.stderr
    err = one_line(done.stderr)
    assert f"--scheduler {plain}: the other end hung up" in err
    assert "a scheduler that requires TLS does so to plain tcp:// clients: give its tls:// " \
        "address and --tls-ca-file, --tls-cert, --tls-key" in err
    assert not (tmp_path / "a.png").exists()


@pytest.mark.parametrize("whose, said", [
    ("stranger", "the scheduler's certificate is not signed by the CA in --tls-ca-file"),
    ("stranger-cert", "the scheduler refused this client's certificate"),
], ids=["another-ca", "a-cert-the-cluster-ca-did-not-sign"])
def test_a_failed_tls_handshake_is_one_line(tls_cluster, certs, tmp_path, capsys, monkeypatch,
                                           whose, said):
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 5.0)
    stranger = certs["stranger"]
    files = stranger if whose == "stranger" else \
        cluster.TLS(certs["cluster"].ca_file, stranger.cert, stranger.key)
    status = main([*COMMANDS["render"](tmp_path), "--scheduler",
                   tls_cluster.scheduler_address, *tls_flags(files)])
    err = one_line(capsys.readouterr().err)
    assert status == 2
    assert f"--scheduler {tls_cluster.scheduler_address}: the TLS handshake failed: {said}" in err
    assert "Traceback" not in err and not (tmp_path / "a.png").exists()
    with pytest.raises(cluster.ClusterError, match="the TLS handshake failed"):
        cluster.connect(tls_cluster.scheduler_address, tls=files)


# --------------------------------------------------------------------------- the flags' checks
@pytest.mark.parametrize("command", list(COMMANDS))
def test_tls_flags_that_do_not_fit_are_one_line_errors(certs, tmp_path, capsys, command):
    mine, locked = certs["cluster"], certs["locked"]
    missing = tmp_path / "nowhere" / "ca.pem"
    cases = [
        (["--scheduler", "tls://127.0.0.1:9"],
         "--scheduler tls://127.0.0.1:9: a tls:// scheduler needs --tls-ca-file and --tls-cert"),
        (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", str(mine.ca_file)],
         "a tls:// scheduler needs --tls-cert too"),
        (["--scheduler", "tcp://127.0.0.1:9", *tls_flags(mine)],
         "need a tls:// scheduler address, not --scheduler tcp://127.0.0.1:9"),
        (["--scheduler", "127.0.0.1:9", *tls_flags(mine)],
         "need a tls:// scheduler address, not --scheduler 127.0.0.1:9"),
        (tls_flags(mine), "are for a cluster: give --scheduler tls://HOST:PORT too"),
        (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", str(missing), "--tls-cert",
          str(mine.cert), "--tls-key", str(mine.key)], f"--tls-ca-file {missing}: no such file"),
        (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", str(mine.key), "--tls-cert",
          str(mine.cert), "--tls-key", str(mine.key)],
         f"--tls-ca-file {mine.key}: not a PEM CA certificate"),
        (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", str(mine.ca_file),
          "--tls-cert", str(mine.cert), "--tls-key", str(certs["stranger"].key)],
         "not a PEM certificate and its private key (key values mismatch)"),
        (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", str(mine.ca_file),
          "--tls-cert", str(mine.cert)],
         "give the key with --tls-key if it is in a file of its own"),
        (["--scheduler", "tls://127.0.0.1:9", *tls_flags(locked)],
         "the key is encrypted with a passphrase"),
    ]
    for flags, said in cases:
        status = main([*COMMANDS[command](tmp_path), *flags])
        err = one_line(capsys.readouterr().err)
        assert status == 2, flags
        assert said in err, (flags, err)
    assert not list(tmp_path.rglob("*.png"))  # checked before anything was rendered


def test_a_key_in_the_certificates_file_is_enough(certs, tmp_path):
    mine = certs["cluster"]
    both = tmp_path / "cert-and-key.pem"
    both.write_bytes(mine.cert.read_bytes() + mine.key.read_bytes())
    files = cluster.TLS(mine.ca_file, both)
    assert cluster.check_scheduler(" tls://127.0.0.1:9 ", files) == "tls://127.0.0.1:9"
    assert files.security().require_encryption


@pytest.mark.parametrize("command", list(COMMANDS))
def test_help_shows_the_tls_flags_with_an_example(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = capsys.readouterr().out
    for flag in ("--tls-ca-file PEM", "--tls-cert PEM", "--tls-key PEM"):
        assert flag in text, flag
    assert f"holorender {command} {PALM.relative_to(ROOT).parent}/" in text  # an example line
    assert "--scheduler tls://HOST:8786 --tls-ca-file ca.pem --tls-cert me.pem" in \
        text.split("examples:", 1)[1]
    said = " ".join(text.split())  # as the terminal's width wraps it
    assert "A plain tcp:// scheduler runs pickled work from anyone who can reach its port" in said
