"""Every resource location a conforming host may pass works; a missing or foreign one is refused, never a crash.

FMI 2.0 passes ``fmuResourceLocation`` as a URI: RFC 8089 allows ``file:/abs`` (the short form),
``file:///abs`` and ``file://localhost/abs``, each percent-encoded. FMI 3.0 passes ``resourcePath``
as a native path ending in a separator. An instance made with any of them must compute exactly
what an instance made with fmpy's own form computes. Each case runs in its own process.
"""
import os
from pathlib import Path
from urllib.parse import quote

import pytest
from contract_fixtures import KINDS, contract_unzipdirs, kind, run_case  # noqa: F401 - fixtures
from fmpy import extract

URI_FORMS = {  # FMI 2.0: the URI of folder ``f`` (absolute, POSIX)
    "file_triple_slash": lambda f: "file://" + quote(f),
    "file_short_form": lambda f: "file:" + quote(f),
    "file_localhost": lambda f: "file://localhost" + quote(f),
    "trailing_slash": lambda f: "file://" + quote(f) + "/",
    "trailing_percent_2F": lambda f: "file://" + quote(f) + "%2F",
    "every_byte_percent_encoded": lambda f: "file://" + "".join(f"%{b:02X}" if b != ord("/") else "/"
                                                                 for b in f.encode()),
    "lowercase_hex_short_form": lambda f: "file:" + "".join(f"%{b:02x}" if b != ord("/") else "/"
                                                             for b in f.encode()),
}
PATH_FORMS = {  # FMI 3.0: the native path of folder ``f``
    "trailing_separator": lambda f: f + os.sep,
    "no_trailing_separator": lambda f: f,
}
AWKWARD_FOLDER = "sbg mesh #1 100% ü"
"""A folder name with a space, '#', '%' and a non-ASCII letter: all percent-encoded in a URI."""


def _assert_same_run(report):
    assert report["instance"], f"instantiation refused: {report['messages']}"
    assert report["init"] == 0 and report["statuses"] == [0, 0, 0]
    assert report["outputs"] == report["twin"]["outputs"]


def _forms(kind):
    return URI_FORMS if kind == "fmi2" else PATH_FORMS


@pytest.mark.parametrize("form", sorted(URI_FORMS))
def test_fmi2_every_rfc8089_file_uri_form_instantiates_and_computes_what_fmpys_form_does(contract_unzipdirs,
                                                                                         form):
    unzipdir = contract_unzipdirs["fmi2"]
    _assert_same_run(run_case(unzipdir, "resource", resource=URI_FORMS[form](str(unzipdir / "resources"))))


@pytest.mark.parametrize("form", sorted(PATH_FORMS) if "fmi3" in KINDS else [])  # FMI 3.0 under test only
def test_fmi3_resource_path_with_or_without_trailing_separator_computes_what_fmpys_form_does(native_fmus,
                                                                                            contract_unzipdirs,
                                                                                            form):
    unzipdir = contract_unzipdirs["fmi3"]
    _assert_same_run(run_case(unzipdir, "resource", resource=PATH_FORMS[form](str(unzipdir / "resources"))))


def test_extraction_folder_with_space_hash_percent_and_non_ascii_name_works_in_every_form(native_fmus, kind,
                                                                                         tmp_path):
    unzipdir = Path(extract(str(native_fmus[kind]), str(tmp_path / AWKWARD_FOLDER)))
    for form, make in _forms(kind).items():
        report = run_case(unzipdir, "resource", resource=make(str(unzipdir / "resources")))
        assert report["instance"], (form, report["messages"])
        _assert_same_run(report)


def test_missing_resource_folder_is_refused_with_a_message_naming_it(contract_unzipdirs, kind, tmp_path):
    missing = tmp_path / "no_such_folder" / "resources"
    resource = missing.as_uri() if kind == "fmi2" else str(missing) + os.sep
    report = run_case(contract_unzipdirs[kind], "refused_instantiation", resource=resource)
    assert report["refused"]
    assert any(str(missing) in m for _, m in report["messages"]), report["messages"]
    assert report["after"]["init"] == 0 and report["after"]["statuses"] == [0]  # the library still works


def test_resource_folder_without_the_fmus_data_is_refused_with_a_message_naming_it(contract_unzipdirs, kind,
                                                                                  tmp_path):
    """Refused at instantiation or, since which data file is read depends on the parameters, at the
    latest at exitInitializationMode with fmi2Error; never a crash."""
    empty = tmp_path / "empty_resources"
    empty.mkdir()
    resource = empty.as_uri() if kind == "fmi2" else str(empty) + os.sep
    report = run_case(contract_unzipdirs[kind], "resource", resource=resource)
    assert not report["instance"] or report["init"] == 3, report
    assert any(str(empty) in m for _, m in report["messages"]), report["messages"]
    assert report["twin"]["statuses"] == [0, 0, 0]


@pytest.mark.parametrize("uri", ["http://example.com/resources", "file://otherhost/tmp/resources", "resources",
                                 ""])
def test_fmi2_uri_that_is_not_a_local_file_uri_is_refused_with_a_message(contract_unzipdirs, uri):
    report = run_case(contract_unzipdirs["fmi2"], "refused_instantiation", resource=uri)
    assert report["refused"] and report["messages"], report
    assert report["after"]["statuses"] == [0]

