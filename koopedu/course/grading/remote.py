"""The grader's side of the learner's process: start it, run its cells, and reach its
objects through proxies, so that the hidden tests run here and decide here.

A :class:`Remote` stands for an object of the learner's process (a function, a class, an
instance): calling it sends the arguments (:mod:`koopedu.course.grading.wire`) and
returns the result as a value or as another :class:`Remote`; its attributes, items,
length, truth, ``float`` and ``np.asarray`` are requested the same way. An exception of the
learner's code is raised here as the grader's own class of the same name when there is
one (``ValueError``, ``koopedu.mpc.MPCFailure``, the guard's ``ReferenceBlocked``), else as
:class:`LearnerError`; warnings are raised again here. What the learner's process cannot
do is reach the verdict: it only ever answers requests.

Objects of the grader that the learner's code receives and that cannot be pickled (a
test's lambda, a controller with a compiled solver) go as handles the learner's code may
call and read public attributes of, called from a frame outside koopedu (the guard treats
the call as the learner's). No module, and no callable from outside koopedu, numpy, scipy
and the hidden tests, is handed out that way.
"""

from __future__ import annotations

import builtins
import os
import signal
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np

from . import wire

__all__ = ["Remote", "Worker", "LearnerError", "GradeStop", "GradeTimeout", "WorkerDied",
           "GuardFault",
           "HIDDEN_MODULE"]

#: ``__name__`` of the namespace the hidden tests run in (their lambdas may be handed out).
HIDDEN_MODULE = "__koopedu_hidden__"
#: Seconds an interrupted learner's process gets to stop before it is killed.
GRACE = 5.0
#: Seconds the learner's process gets to start (Python, IPython, numpy, koopedu).
STARTUP = 300.0
_SHAREABLE = ("koopedu", "numpy", "scipy", HIDDEN_MODULE)

_TRAMPOLINE: dict = {"__name__": "__koopedu_learner__"}
exec(compile("def call(f, a, k):\n    return f(*a, **k)\n"
             "def attr(o, n):\n    return getattr(o, n)\n", "<learner>", "exec"), _TRAMPOLINE)


class GradeStop(BaseException):
    """The grading of a cell stops (not an ``Exception``: a check does not catch it)."""


class GradeTimeout(GradeStop):
    """The cell ran longer than its time."""


class WorkerDied(GradeStop):
    """The learner's process ended (crashed, ran out of memory, exited) or was killed."""


class GuardFault(GradeStop):
    """The learner's process could not block the answers of the exercise being graded (the
    guard's table names something that is not there): the grader's fault, no points."""


class LearnerError(Exception):
    """An exception of the learner's code of a class the grader does not have."""


def _known(name: str) -> type | None:
    """The grader's class ``"module:qualname"`` if it is an Exception or Warning class of
    an already imported module (never imported on the learner's word), else None."""
    module_name, _, qualname = name.partition(":")
    if module_name == "builtins":
        obj = getattr(builtins, qualname, None) if qualname.isidentifier() else None
    else:
        module = sys.modules.get(module_name)
        if module is None or module_name == "__main__":
            return None
        obj = module
        for part in qualname.split("."):
            if not part.isidentifier():
                return None
            obj = getattr(obj, part, None)
    if isinstance(obj, type) and issubclass(obj, (Exception, Warning)):
        return obj
    return None


#: Exceptions that steer control flow rather than report an error: never raised as such.
_FLOW = (StopIteration, StopAsyncIteration)


def _exception(error: dict) -> BaseException:
    """The grader's counterpart of an exception of the learner's code."""
    from koopedu.course.guard import ReferenceBlocked

    kind = str(error.get("type", "Error"))
    message = str(error.get("message", ""))
    if error.get("where"):
        message += f" (your code, {error['where']})"
    base = next((c for c in map(_known, map(str, error.get("mro", ()))) if c is not None),
                None)
    if base is ReferenceBlocked:
        return ReferenceBlocked(str(error.get("message", "")))
    if base is None or not issubclass(base, Exception) or issubclass(base, _FLOW):
        base = LearnerError          # StopIteration would end a map() in a check: no pass
    if base.__name__ == kind:
        try:
            return base(message)
        except Exception:  # noqa: BLE001 - a class whose constructor wants more
            pass
    name = kind if kind.isidentifier() else "LearnerError"
    try:
        cls = type(name, (base,), {"__init__": lambda self, m: Exception.__init__(self, m),
                                   "__str__": lambda self: str(self.args[0]),
                                   "__module__": base.__module__})
        return cls(message)
    except TypeError:
        return type(name, (LearnerError,), {})(message)


def _warn_again(entries) -> None:
    for category, message in entries if isinstance(entries, list) else ():
        cls = _known(str(category))
        if cls is None or not issubclass(cls, Warning):
            cls = UserWarning
        warnings.warn(str(message), cls, stacklevel=4)


class Remote:
    """An object of the learner's process (see the module's docstring)."""

    __slots__ = ("_worker", "_id", "_type", "_callable")

    def __init__(self, worker: Worker, data: dict):
        self._worker, self._id = worker, data.get("id")
        self._type, self._callable = str(data.get("type", "object")), bool(data.get("callable"))

    def _ask(self, op: str, **fields):
        return self._worker.request({"op": op, "id": self._id, **fields})

    def __call__(self, *args, **kwargs):
        if not self._callable:
            raise TypeError(f"'{self._type}' object (the notebook's) is not callable")
        return self._worker.call(self, args, kwargs)

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        return self._ask("attr", name=name)

    def __getitem__(self, key):
        return self._ask("item", key=self._worker.out(key))

    def __len__(self):
        return self._ask("len")

    def __bool__(self):
        return bool(self._ask("bool") is True)

    def __iter__(self):
        items = self._ask("list")
        if type(items) is not list:
            raise TypeError(f"'{self._type}' object (the notebook's) is not iterable")
        return iter(items)

    def __array__(self, dtype=None, copy=None):
        value = self._ask("array")
        if type(value) is not np.ndarray:
            raise TypeError(f"the notebook's '{self._type}' is not an array of numbers")
        return value if dtype is None else value.astype(dtype)

    def __float__(self):
        return float(self._number("float", float))

    def __int__(self):
        return int(self._number("int", int))

    def __index__(self):
        return int(self._number("index", int))

    def __complex__(self):
        return complex(self._number("complex", complex))

    def _number(self, op, kind):
        value = self._ask(op)
        if type(value) is not kind:
            raise TypeError(f"the notebook's '{self._type}' gave no {kind.__name__}")
        return value

    def __repr__(self):
        text = self._ask("repr")
        return text if type(text) is str else f"<the notebook's {self._type}>"

    def __str__(self):
        text = self._ask("str")
        return text if type(text) is str else repr(self)

    def __reduce__(self):
        raise TypeError("an object of the learner's process cannot be pickled")


class Worker:
    """The learner's process (:mod:`koopedu.course.grading.worker`) and its channel.

    ``deadline`` (``time.monotonic()``) bounds every wait; when it passes, the process is
    interrupted (SIGINT), and killed if it has not answered :data:`GRACE` seconds later.
    ``block`` names the exercise ids whose answers the guard refuses during requests.
    """

    def __init__(self, cwd: str | os.PathLike, env: dict | None = None):
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        self._stderr = tempfile.TemporaryFile()
        code = "from koopedu.course.grading.worker import main; main()"
        try:
            self.proc = subprocess.Popen(
                [sys.executable, "-c", code, str(to_child_r), str(from_child_w)],
                pass_fds=(to_child_r, from_child_w), cwd=str(cwd),
                env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                stderr=self._stderr, start_new_session=True)
        finally:
            os.close(to_child_r)
            os.close(from_child_w)
        self.channel = wire.Channel(from_child_r, to_child_w, self.serve)
        self.deadline: float | None = None
        self.block: tuple[str, ...] = ()
        self.dead: str | None = None        # why the process is gone
        self.timed_out = False              # the deadline passed in the current cell
        self.waiting = False                # inside a wait for the learner's process
        self._interrupted = False
        self.exposed: dict[int, object] = {}
        self._exposed_ids: dict[int, int] = {}
        try:
            hello = wire.receive(self.channel.rfd, time.monotonic() + STARTUP)
            if hello.get("ready") is not True:
                raise wire.WireError("no greeting")
        except (wire.Closed, wire.Expired, wire.WireError) as exc:
            self.kill(f"it did not start ({type(exc).__name__}){stderr_reason(self)}")

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        if self.dead is None:
            try:
                wire.send(self.channel.wfd, {"op": "bye", "rid": 0})
            except (wire.Closed, OSError):
                pass
            try:
                self.proc.wait(timeout=2)
            except subprocess.TimeoutExpired:
                pass
        self.kill("closed")
        for fd in (self.channel.rfd, self.channel.wfd):
            try:
                os.close(fd)
            except OSError:
                pass
        self._stderr.close()

    def kill(self, why: str) -> None:
        if self.dead is None:
            self.dead = why
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:  # pragma: no cover - a process that ignores SIGKILL
            pass

    def stderr_tail(self, n: int = 300) -> str:
        try:
            self._stderr.seek(0)
            text = self._stderr.read().decode("utf-8", "replace").strip()
        except (OSError, ValueError):
            return ""
        return text[-n:]

    def __enter__(self) -> Worker:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ requests
    def _expired(self) -> float:
        self.timed_out = True
        if not self._interrupted:
            self._interrupted = True
            try:
                os.kill(self.proc.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
            return time.monotonic() + GRACE
        self.kill("it did not stop when interrupted after its time ran out")
        raise GradeTimeout

    def request(self, message: dict, raw: bool = False):
        """Send a request; return the decoded value (or the raw reply)."""
        if self.dead is not None:
            raise WorkerDied(self.dead)
        if self.deadline is not None and time.monotonic() >= self.deadline and self.timed_out:
            raise GradeTimeout
        self._interrupted = False
        self.waiting = True
        try:
            reply = self.channel.request({**message, "block": list(self.block)},
                                         deadline=self.deadline, expired=self._expired)
        except wire.Closed:
            try:
                code = self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                code = None
            self.kill(f"it ended (exit status {code})" if code is not None else "it ended")
            raise WorkerDied(self.dead) from None
        except wire.WireError as exc:
            self.kill(f"it sent a malformed message ({exc})")
            raise WorkerDied(self.dead) from None
        finally:
            self.waiting = False
        if reply.get("guard") and isinstance(reply.get("error"), dict):
            err = reply["error"]
            raise GuardFault(f"the grader could not block the library's answers to "
                             f"{', '.join(self.block)}: {err.get('type')}: {err.get('message')}")
        if raw:
            return reply
        _warn_again(reply.get("warnings"))
        if "error" in reply:
            error = reply["error"] if isinstance(reply["error"], dict) else {}
            if self._interrupted and error.get("type") == "KeyboardInterrupt":
                raise GradeTimeout
            raise _exception(error)
        try:
            return self.into(reply.get("value"))
        except wire.WireError as exc:
            raise LearnerError(f"the notebook's value could not be read: {exc}") from None

    def run_cell(self, source: str) -> dict:
        """Execute a code cell; the raw reply (``ok``, ``error``, ``out``)."""
        return self.request({"op": "run", "source": source}, raw=True)

    def get(self, name: str):
        return self.request({"op": "get", "name": name})

    def cpu_seconds(self) -> float:
        """CPU time the learner's process has used (user + system, s), as the operating
        system counts it (``/proc/<pid>/stat``), so that a check timing the learner's code
        sees neither the wire nor the other processes on the machine, and nothing the
        learner's process says about itself; the grader's wall clock where there is no
        ``/proc``."""
        try:
            with open(f"/proc/{self.proc.pid}/stat", "rb") as f:
                fields = f.read().rsplit(b")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except (OSError, ValueError, IndexError, AttributeError):
            return time.monotonic()

    def call(self, remote: Remote, args: tuple, kwargs: dict):
        reply = self.request({"op": "call", "id": remote._id, "args": self.out(tuple(args)),
                              "kwargs": self.out(dict(kwargs))}, raw=True)
        _warn_again(reply.get("warnings"))
        if "error" in reply:
            error = reply["error"] if isinstance(reply["error"], dict) else {}
            if self._interrupted and error.get("type") == "KeyboardInterrupt":
                raise GradeTimeout
            raise _exception(error)
        try:
            for key, data in reply.get("mutated", ()) or ():
                self._write_back(args, kwargs, self.into(key), self.into(data))
            return self.into(reply.get("value"))
        except (wire.WireError, TypeError, ValueError) as exc:
            raise LearnerError(f"the notebook's value could not be read: {exc}") from None

    @staticmethod
    def _write_back(args, kwargs, key, new) -> None:
        """The learner's code changed an array argument in place: change the caller's."""
        old = (args[key] if type(key) is int and 0 <= key < len(args)
               else kwargs.get(key) if type(key) is str else None)
        if (type(old) is np.ndarray and type(new) is np.ndarray and old.shape == new.shape
                and old.flags.writeable):
            np.copyto(old, new, casting="unsafe")

    # ------------------------------------------------------------------ encoding
    def _expose(self, obj) -> dict:
        """A handle to a grader object for the learner's code (see the module docstring)."""
        module = getattr(obj, "__module__", None) or type(obj).__module__ or ""
        if isinstance(obj, type(os)) or not any(
                module == m or module.startswith(m + ".") for m in _SHAREABLE):
            raise TypeError(f"a {type(obj).__name__} of the grader's is not given to the "
                            "notebook's code")
        key = id(obj)
        n = self._exposed_ids.get(key)
        if n is None or self.exposed.get(n) is not obj:
            n = len(self.exposed) + 1
            self.exposed[n], self._exposed_ids[key] = obj, n
        return {"t": "cb", "id": n, "callable": callable(obj)}

    def _own(self, obj) -> dict | None:
        if type(obj) is Remote and obj._worker is self:
            return {"t": "ref", "id": obj._id}
        return None

    def out(self, obj):
        return wire.encode(obj, handle=self._expose, pickled=True, own=self._own)

    def into(self, data):
        def cb(d):
            try:
                return self.exposed[d["id"]]
            except (KeyError, TypeError):
                raise wire.WireError(f"no grader object {d.get('id')!r}") from None

        return wire.decode(data, ref=lambda d: Remote(self, d), cb=cb)

    def _refuse_answer(self, target) -> None:
        """Raise ``ReferenceBlocked`` if ``target`` (a grader's function, bound method or
        class the learner's code asks to call) is an answer of the exercise being graded:
        the grader's process is not blocked, so its objects would otherwise compute the
        answer for the learner (``controller.model.simulate`` of a model that cannot be
        copied)."""
        if not self.block:
            return
        from koopedu.course import guard

        fn = getattr(target, "__func__", target)
        if isinstance(fn, type):
            fn = vars(fn).get("__init__")
        fn = guard._unguarded(fn)
        for exercise in self.block:
            for path in guard.ANSWERS.get(exercise, ()):
                try:
                    answers = guard._answer_functions(path)
                except (LookupError, ValueError):
                    continue
                for answer, shown in answers:
                    if fn is answer:
                        raise guard.ReferenceBlocked(
                            f"{shown} is the library's own answer to exercise {exercise}, "
                            f"so it is not available to your code while that exercise is "
                            f"checked: the exercise asks you to build it yourself (other "
                            f"koopedu functions are fine).")

    def serve(self, message: dict) -> dict:
        """A request of the learner's code on one of the grader's objects."""
        from .worker import describe

        try:
            target = self.exposed[message.get("id")]
            op = message.get("op")
            if op == "call":
                args = self.into(message.get("args"))
                kwargs = self.into(message.get("kwargs"))
                if type(args) is not tuple or type(kwargs) is not dict:
                    raise wire.WireError("malformed call")
                self._refuse_answer(target)
                value = _TRAMPOLINE["call"](target, args, kwargs)
            elif op == "attr":
                name = str(message.get("name"))
                if name.startswith("_"):
                    raise AttributeError(f"the grader's objects show only public attributes, "
                                         f"not {name!r}")
                value = _TRAMPOLINE["attr"](target, name)
            elif op == "item":
                value = target[self.into(message.get("key"))]
            elif op == "len":
                value = len(target)
            else:
                raise wire.WireError(f"unknown request {op!r}")
            return {"value": self.out(value)}
        except GradeStop:
            raise
        except Exception as exc:  # noqa: BLE001 - goes back to the learner's code
            return {"error": describe(exc)}


def stderr_reason(worker: Worker) -> str:
    tail = worker.stderr_tail()
    return f" (its last words: {tail.splitlines()[-1][:200]})" if tail else ""

