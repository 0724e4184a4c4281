"""The ``openai`` backend and LLM judge against a scripted OpenAI-compatible server on 127.0.0.1."""

import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from types import SimpleNamespace

import pyarrow as pa
import pytest
from test_language_rules import instance

from phygrasp import tracking
from phygrasp.language import judge_hard_set, split_instances, summarise_instances
from phygrasp.schemas import INSTANCES, LANGUAGE, SPLITS, read_table, write_table
from phygrasp.workflow import job

KEY_ENV = "PHYGRASP_TEST_LLM_KEY"
SECRET = "sk-test-9f8e7d6c5b4a-DO-NOT-LEAK"


def ok(text):
    return 200, json.dumps({"choices": [{"message": {"role": "assistant", "content": text}}]}).encode(), 0.0


class Server:
    """ThreadingHTTPServer whose reply is ``behave(body, attempt)`` -> (code, bytes, delay_s);
    ``attempt`` counts the requests seen with the same user message (0 for the first)."""

    def __init__(self, behave):
        self.behave, self.requests, self.lock, self.seen = behave, [], threading.Lock(), {}
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self):
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                user = body["messages"][-1]["content"]
                with outer.lock:
                    attempt = outer.seen.get(user, 0)
                    outer.seen[user] = attempt + 1
                    outer.requests.append(
                        {"path": self.path, "headers": {k.lower(): v for k, v in self.headers.items()}, "body": body}
                    )
                code, payload, delay = outer.behave(body, attempt)
                time.sleep(delay)
                try:
                    self.send_response(code)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(payload)))
                    self.end_headers()
                    self.wfile.write(payload)
                except OSError:  # the client gave up (timeout test)
                    pass

            def log_message(self, *args):
                pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True)
        self.thread.start()
        self.base_url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def serve(monkeypatch):
    monkeypatch.setenv("no_proxy", "*")
    monkeypatch.setenv("NO_PROXY", "*")
    monkeypatch.setenv(KEY_ENV, SECRET)
    servers = []

    def start(behave):
        servers.append(Server(behave))
        return servers[-1]

    yield start
    for s in servers:
        s.close()


def cfg_for(server, **openai):
    return {
        "summary": {"backend": "openai", "max_new_tokens": 32},
        "hard_set": {"backend": "openai"},
        "openai": {
            "base_url": server.base_url,
            "model": "test-model",
            "api_key_env": KEY_ENV,
            "concurrency": 3,
            "timeout_s": 2.0,
            "max_retries": 2,
            "backoff_s": 0.01,
            **openai,
        },
    }


ROWS = [
    instance("faucet_1:0", "faucet", ["switch", "frame", "spout"], ["plastic", "brass", "fiberglass"]),
    instance("mug_2:0", "mug", ["body", "handle"], ["porcelain", "rubber"]),
    instance("knife_3:0", "knife", ["blade", "handle"], ["steel", "wood"], preference=[0.1, 0.9]),
    instance("lamp_4:0", "lamp", ["base", "neck", "shade"], ["brass", "rubber", "glass"]),
]
TABLE = pa.Table.from_pylist(ROWS, schema=INSTANCES)


def category_of(body):
    return body["messages"][-1]["content"].split("There is a", 1)[1].split(",")[0].strip(" n")


def echo(body, attempt):
    return ok(f"A short summary of the {category_of(body)}.")


def statuses(table):
    return dict(zip(table.column("instance_id").to_pylist(), table.column("status").to_pylist()))


def test_success_sends_key_model_and_prompt_and_keeps_row_order(serve):
    server = serve(echo)
    out = summarise_instances(TABLE, cfg_for(server), 0, None)
    assert out.schema == LANGUAGE
    assert out.column("summary").to_pylist() == [f"A short summary of the {r['category']}." for r in ROWS]
    assert set(statuses(out).values()) == {"ok"} and set(out.column("model").to_pylist()) == {"test-model"}
    assert len(server.requests) == len(ROWS)
    req = server.requests[0]
    assert req["path"] == "/v1/chat/completions" and req["headers"]["authorization"] == f"Bearer {SECRET}"
    assert req["body"]["model"] == "test-model" and req["body"]["max_tokens"] == 32
    assert req["body"]["messages"][0]["role"] == "system" and "Role:" in req["body"]["messages"][0]["content"]


def test_azure_style_api_key_header(serve):
    server = serve(echo)
    summarise_instances(TABLE.slice(0, 1), cfg_for(server, auth_header="api-key"), 0, None)
    headers = server.requests[0]["headers"]
    assert headers["api-key"] == SECRET and "authorization" not in headers


def test_429_then_success_is_retried(serve):
    server = serve(lambda body, attempt: (429, b'{"error": "slow down"}', 0.0) if attempt == 0 else echo(body, attempt))
    out = summarise_instances(TABLE, cfg_for(server), 0, None)
    assert set(statuses(out).values()) == {"ok"}
    assert len(server.requests) == 2 * len(ROWS)


def test_500_forever_is_a_recorded_failure_and_the_run_continues(serve):
    def behave(body, attempt):
        return (500, b"boom", 0.0) if category_of(body) == "mug" else echo(body, attempt)

    server = serve(behave)
    out = summarise_instances(TABLE, cfg_for(server), 0, None)
    st = statuses(out)
    assert st.pop("mug_2:0") == "failed: http 500 after 2 retries"
    assert set(st.values()) == {"ok"}
    row = out.to_pylist()[1]
    assert row["summary"] is None and row["paragraph"].startswith("There is a mug")
    assert sum(category_of(r["body"]) == "mug" for r in server.requests) == 3  # 1 + max_retries


def test_client_errors_are_not_retried(serve):
    server = serve(lambda body, attempt: (401, b'{"error": "bad key"}', 0.0))
    out = summarise_instances(TABLE.slice(0, 1), cfg_for(server), 0, None)
    assert statuses(out) == {"faucet_1:0": "failed: http 401"} and len(server.requests) == 1


@pytest.mark.parametrize(
    "payload,reason",
    [
        (b"<html>502 gateway</html>", "failed: bad response (not JSON)"),
        (b'{"id": "x", "object": "chat.completion"}', "failed: bad response (no choices[0].message.content)"),
        (json.dumps({"choices": [{"message": {"content": "  "}}]}).encode(), "failed: empty reply"),
    ],
)
def test_garbage_body_is_a_recorded_failure(serve, payload, reason):
    server = serve(lambda body, attempt: (200, payload, 0.0))
    out = summarise_instances(TABLE.slice(0, 2), cfg_for(server), 0, None)
    assert set(statuses(out).values()) == {reason}
    assert out.column("summary").null_count == 2


# a timeout that a prompt local reply meets even on a loaded machine, and a delay far past it
TIMEOUT_S, LATE_S = 1.0, 4.0


def test_slow_response_past_the_timeout_is_retried_then_recorded(serve):
    def behave(body, attempt):
        if category_of(body) == "faucet":
            return ok("too late")[:2] + (LATE_S,)  # always slower than the timeout
        if category_of(body) == "mug" and attempt == 0:
            return ok("too late")[:2] + (LATE_S,)  # slow once, then fine
        return echo(body, attempt)

    server = serve(behave)
    out = summarise_instances(TABLE, cfg_for(server, timeout_s=TIMEOUT_S, max_retries=1), 0, None)
    st = statuses(out)
    assert st["faucet_1:0"] == "failed: timeout after 1 retries"
    assert st["mug_2:0"] == "ok" and out.column("summary").to_pylist()[1] == "A short summary of the mug."


def test_rerun_hits_the_cache_and_sends_no_request(serve, tmp_path):
    def behave(body, attempt):
        return (500, b"down", 0.0) if category_of(body) == "lamp" else echo(body, attempt)

    server = serve(behave)
    cfg = cfg_for(server, max_retries=0)
    first = summarise_instances(TABLE, cfg, 0, tmp_path / "cache")
    assert len(server.requests) == 4
    second = summarise_instances(TABLE, cfg, 0, tmp_path / "cache")
    assert second.equals(first)
    assert len(server.requests) == 5  # only the failed lamp is asked again
    assert [category_of(r["body"]) for r in server.requests[4:]] == ["lamp"]
    other_model = summarise_instances(TABLE.slice(0, 1), cfg_for(server, model="other"), 0, tmp_path / "cache")
    assert other_model.column("status").to_pylist() == ["ok"] and len(server.requests) == 6


def judge_inputs():
    splits = split_instances(TABLE, {"split": {"train": 0.0, "val": 0.0, "test": 1.0}}, 0)
    language = summarise_instances(TABLE, {}, 0, None)
    return splits, language


def test_openai_judge_parses_strictly_and_retries_unparseable_once(serve):
    replies = {
        "faucet": ["A"],
        "mug": ["Category A or B?", "B"],
        "knife": ["I don't know"],
        "lamp": ["maybe", "A or B"],
    }

    def behave(body, attempt):  # a follow-up carries 4 messages: question, reply, reminder
        cat = next(c for c in replies if c in body["messages"][1]["content"])
        return ok(replies[cat][min(len(body["messages"]) // 2 - 1, len(replies[cat]) - 1)])

    server = serve(behave)
    splits, language = judge_inputs()
    out = judge_hard_set(splits, language, TABLE, cfg_for(server), 0, None)
    assert out.schema == SPLITS
    got = {r["instance_id"]: (r["judge_answer"], r["hard"], r["judge_reply"]) for r in out.to_pylist()}
    assert got == {
        "faucet_1:0": ("A", True, "A"),
        "mug_2:0": ("B", False, "B"),
        "knife_3:0": ("unknown", False, "I don't know"),
        "lamp_4:0": ("unparseable", False, "A or B"),
    }
    assert len(server.requests) == 6  # 4 first questions + one follow-up each for mug and lamp
    follow_up = [r["body"]["messages"] for r in server.requests if len(r["body"]["messages"]) == 4]
    assert len(follow_up) == 2 and all(m[2]["role"] == "assistant" for m in follow_up)
    assert set(out.column("judge_backend").to_pylist()) == {"openai"}
    judged = language.column("summary").to_pylist()
    assert any(judged[0] in r["body"]["messages"][1]["content"] for r in server.requests)  # judges the summary


def test_api_key_never_reaches_logs_mlflow_params_parquet_or_cache(serve, tmp_path, monkeypatch):
    for key in (tracking.URI_ENV, tracking.PARENT_ENV, tracking.EXPERIMENT_ENV):
        monkeypatch.delenv(key, raising=False)

    def behave(body, attempt):
        cat = category_of(body)
        if cat == "faucet":
            return 500, b"boom", 0.0
        if cat == "mug":
            return ok("late")[:2] + (LATE_S,)
        if cat == "knife" and attempt == 0:
            return 429, b"{}", 0.0
        return echo(body, attempt)

    server = serve(behave)
    cfg = cfg_for(server, timeout_s=TIMEOUT_S, max_retries=1)
    db, log_file = tmp_path / "mlflow.db", tmp_path / "job.log"
    tracking.start_invocation(db, "exp", {"language": cfg}, repo=tmp_path)
    smk = SimpleNamespace(log=[str(log_file)], wildcards={"shard": "0"}, params=cfg)
    with job(smk, "summarise_language"):
        out = summarise_instances(TABLE, cfg, 0, tmp_path / "cache")
        write_table(out, tmp_path / "language.parquet", LANGUAGE)
    tracking.end_invocation("FINISHED")
    assert server.requests[0]["headers"]["authorization"] == f"Bearer {SECRET}"  # it was really sent
    assert "retry" in log_file.read_text()  # the log saw the retries
    st = statuses(read_table(tmp_path / "language.parquet", LANGUAGE))
    assert st["faucet_1:0"].startswith("failed: http 500") and st["mug_2:0"].startswith("failed: timeout")

    from mlflow.tracking import MlflowClient

    client = MlflowClient(tracking_uri=tracking.tracking_uri(db))
    runs = client.search_runs([client.get_experiment_by_name("exp").experiment_id])
    params = {k: v for r in runs for k, v in r.data.params.items()}
    assert params["openai.api_key_env"] == KEY_ENV
    assert SECRET not in json.dumps(params)
    files = [log_file, tmp_path / "language.parquet", db, *(tmp_path / "cache").rglob("*")]
    for path in files:
        if path.is_file():
            assert SECRET.encode() not in path.read_bytes(), path


def test_openai_judge_failure_is_recorded_and_failed_summaries_fall_back_to_the_paragraph(serve):
    def behave(body, attempt):
        return (503, b"", 0.0) if "knife" in body["messages"][1]["content"] else ok("B")

    server = serve(behave)
    splits, language = judge_inputs()
    status = language.column("status").to_pylist()
    status[1] = "failed: http 500 after 2 retries"  # the mug's summary failed
    language = language.set_column(language.schema.get_field_index("status"), "status", pa.array(status))
    out = {r["instance_id"]: r for r in judge_hard_set(splits, language, TABLE, cfg_for(server), 0, None).to_pylist()}
    assert out["knife_3:0"]["judge_answer"] == "failed" and not out["knife_3:0"]["hard"]
    assert out["knife_3:0"]["judge_reply"] == "failed: http 503 after 2 retries"
    assert out["mug_2:0"]["judge_answer"] == "B"
    mug = [r for r in server.requests if "mug" in r["body"]["messages"][1]["content"]]
    assert len(mug) == 1 and "There is a mug, it has several parts" in mug[0]["body"]["messages"][1]["content"]
