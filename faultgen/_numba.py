"""numba (and BLAS) settings shared by faultgen's numerical code.

:data:`FASTMATH` are the LLVM fast-math flags of the kernels: re-association
and contraction let the small dot products vectorise; NaN and Inf semantics
are kept, so that divergence is still detected.

:func:`njit` is the decorator of every faultgen kernel: ``numba.njit`` with,
for ``cache=True``, faultgen's own on-disk cache (:func:`kernel_cache_root`).
numba is imported when the first kernel module is, never by ``import faultgen``,
and nothing process-wide is changed: neither ``numba.config`` (``CACHE_DIR``
in particular) nor numba's list of cache locators, so other libraries' cached
functions stay where numba puts them [1]_.

Why a cache of our own: numba's on-disk cache (``cache=True``) checks only the
source file of the cached function itself [1]_: when ``model/bearing.py``
changes, the compiled ``solver/newmark.integrate`` that inlines it would still
be loaded, stale. faultgen's kernels are therefore cached with a source stamp
that is a hash of every module holding numba kernels (:func:`kernel_modules`:
found, not listed, so that a new kernel module cannot be forgotten): changing
any of them compiles afresh (the stale index is overwritten, so the
cache does not grow with every edit). The cache is a per-function
``numba.core.caching.FunctionCache`` whose locator is faultgen's, set on the
dispatcher exactly as ``Dispatcher.enable_caching`` sets numba's [2]_.

References
----------
.. [1] numba documentation, "Notes on Caching" and ``NUMBA_CACHE_DIR``,
   https://numba.readthedocs.io/en/stable/developer/caching.html
.. [2] numba source, ``numba/core/caching.py`` (``_CacheLocator``,
   ``CompileResultCacheImpl``, ``FunctionCache``) and
   ``numba/core/dispatcher.py`` (``Dispatcher.enable_caching``).
"""
from __future__ import annotations

import functools
import hashlib
import inspect
import os
import sys
from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent

FASTMATH = {"reassoc", "contract", "nsz", "arcp"}

# The kernels the integrator calls are inlined at numba IR level (inline="always"):
# otherwise a caller compiled while its callee is already in the on-disk cache links
# the cached callee instead of inlining it, and rounds differently from a caller
# compiled together with it; with worker processes compiling concurrently on a cold
# cache, datasets then differed in the last bit between runs.


@functools.lru_cache(maxsize=None)
def borrowing():
    """``(borrow, keep_alive)``: numba intrinsics for reference-count-free array views in a kernel.

    ``borrow(a)`` is a view of the array ``a`` (same data, shape and strides)
    that holds no reference (its meminfo is NULL); ``keep_alive(x)`` does
    nothing but is a use of ``x``.

    numba counts the references to every array a kernel binds: each copy of an
    array variable, each slice and each array argument of an inlined function
    costs an atomic increment and decrement of the array's count, unless
    numba's reference-count pruning removes the pair, which it does not in a
    loop as branchy as the integrator's (measured: about 200 atomic pairs per
    step, 40 % of the step time). A borrowed view, and every view made from
    it, costs none.

    A view must not outlive its array: borrow the arguments of the kernel (its
    caller holds them) or arrays the kernel allocates and keeps alive with
    ``keep_alive(array)`` (or a tuple of arrays) after its last use of the
    views, since numba frees an array after the last use of its own variable.
    Never return or store a borrowed view.
    """
    import numba

    if numba.config.DISABLE_JIT:  # the kernels run as Python: the array itself, nothing to keep
        return (lambda a: a), (lambda x: None)
    from numba.core import types
    from numba.extending import intrinsic
    from numba.np.arrayobj import make_array, populate_array

    @intrinsic
    def borrow(typingctx, arr):
        if not isinstance(arr, types.Array):
            return None

        def codegen(context, builder, sig, args):
            src = make_array(arr)(context, builder, value=args[0])
            dst = make_array(arr)(context, builder)
            populate_array(dst, data=src.data, shape=src.shape, strides=src.strides, itemsize=src.itemsize,
                           meminfo=None)
            return dst._getvalue()

        return arr(arr), codegen

    @intrinsic
    def keep_alive(typingctx, value):
        def codegen(context, builder, sig, args):
            return context.get_dummy_value()

        return types.none(value), codegen

    return borrow, keep_alive


def single_threaded_blas():
    """Context manager: BLAS/LAPACK on one thread.

    Multi-threaded OpenBLAS sums in an order that depends on the thread count,
    so an eigen-solution or a product computed in a worker process (one thread
    per worker) and in the main process (all cores) differ in the last bits —
    and so would the datasets. The matrices here are small (~250 DOF): one
    thread is as fast.

    The controller of threadpoolctl's scan of the process's shared libraries (a
    millisecond or more, paid at every call of ``threadpool_limits``; several per run
    before) is kept until a module has been imported since (a new BLAS comes with a
    new extension module).
    """
    controller, n_modules = _BLAS_CONTROLLER
    if controller is None or n_modules != len(sys.modules):
        from threadpoolctl import ThreadpoolController

        controller = ThreadpoolController()
        _BLAS_CONTROLLER[:] = [controller, len(sys.modules)]
    return controller.limit(limits=1, user_api="blas")


#: the threadpoolctl controller of :func:`single_threaded_blas` and ``len(sys.modules)`` when it was made
_BLAS_CONTROLLER: list = [None, -1]


def kernel_modules(package_dir: str | Path | None = None) -> tuple[str, ...]:
    """The modules of the package that may hold numba kernels, relative POSIX paths, sorted.

    Every ``.py`` file of the package whose text contains ``njit`` (this module
    among them, for :data:`FASTMATH`): a superset of the kernel modules, found
    rather than listed. ``package_dir`` defaults to the installed ``faultgen``.
    """
    here = Path(package_dir) if package_dir is not None else _PACKAGE_DIR
    return tuple(sorted(p.relative_to(here).as_posix() for p in here.rglob("*.py") if b"njit" in p.read_bytes()))


def kernel_sources_digest(package_dir: str | Path | None = None) -> str:
    """SHA-256 (hex) of the kernel modules (:func:`kernel_modules`) of the package at ``package_dir``.

    This is the source stamp of every cached kernel: it changes when any kernel
    module changes, is added or is removed. ``package_dir`` defaults to the
    installed ``faultgen`` directory. Raises ``OSError`` if a module cannot be read.
    """
    here = Path(package_dir) if package_dir is not None else _PACKAGE_DIR
    digest = hashlib.sha256()
    for name in kernel_modules(here):
        digest.update(name.encode() + b"\0")
        digest.update((here / name).read_bytes())
    return digest.hexdigest()


@functools.lru_cache(maxsize=None)
def _installed_digest() -> str:
    return kernel_sources_digest()


def kernel_cache_root() -> Path:
    """faultgen's directory of compiled kernels (it may not exist yet).

    ``<NUMBA_CACHE_DIR>/faultgen`` when numba's cache directory is set (by the
    environment variable or ``numba.config.CACHE_DIR``, which is read, never
    written), else ``$XDG_CACHE_HOME/faultgen/numba`` (``~/.cache/faultgen/numba``).
    If it is not writable the kernels are cached beside their sources
    (``__pycache__``, numba's default) and, failing that, not at all.
    """
    import numba

    if numba.config.CACHE_DIR:
        return Path(numba.config.CACHE_DIR) / "faultgen"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "faultgen" / "numba"


@functools.lru_cache(maxsize=None)
def _kernel_cache_class():
    """``FunctionCache`` subclass whose only locator is :class:`_KernelLocator` (built on first use)."""
    from numba.core import caching

    class _KernelLocator(caching._CacheLocator):
        """Locator of a faultgen kernel: faultgen's directory, stamp = hash of all kernel modules."""

        def __init__(self, py_func, py_file, root):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            parent = os.path.dirname(py_file)
            # one sub-directory per source directory (as numba's own locators): checkouts do not collide
            sub = f"{os.path.basename(parent)}_{hashlib.sha1(parent.encode()).hexdigest()}"
            self._cache_path = os.path.join(root, sub)

        def get_cache_path(self):
            return self._cache_path

        def get_source_stamp(self):
            return _installed_digest()

        def get_disambiguator(self):
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            try:
                _installed_digest()
            except OSError:  # sources unreadable (zipped install): no cache rather than a stale one
                return None
            py_file = os.path.abspath(py_file)
            for root in (kernel_cache_root(), Path(py_file).parent / "__pycache__"):
                self = cls(py_func, py_file, str(root))
                try:
                    self.ensure_cache_path()
                except OSError:
                    continue
                return self
            return None

    class _KernelCacheImpl(caching.CompileResultCacheImpl):
        _locator_classes = [_KernelLocator]

    class KernelFunctionCache(caching.FunctionCache):
        _impl_class = _KernelCacheImpl

    return KernelFunctionCache


def _enable_kernel_cache(dispatcher) -> None:
    """Give ``dispatcher`` faultgen's on-disk cache (what ``Dispatcher.enable_caching`` does for numba's)."""
    if not hasattr(dispatcher, "_cache"):  # NUMBA_DISABLE_JIT: a plain Python function
        return
    py_file = Path(inspect.getfile(dispatcher.py_func)).resolve()
    if not py_file.is_relative_to(_PACKAGE_DIR):
        raise RuntimeError(f"faultgen._numba.njit(cache=True) on {dispatcher.py_func.__qualname__} of {py_file}: "
                           "the kernel cache is stamped with faultgen's kernel modules only; use numba.njit")
    try:
        dispatcher._cache = _kernel_cache_class()(dispatcher.py_func)
    except RuntimeError:  # no writable cache directory: compile in every process
        pass


def njit(*args, **options):
    """``numba.njit`` for faultgen's kernels; ``cache=True`` uses faultgen's own cache.

    Same call forms as ``numba.njit`` (``@njit``, ``@njit(**options)``,
    ``@njit(signature, **options)``). With ``cache=True`` the compiled code is kept
    in :func:`kernel_cache_root`, stamped with :func:`kernel_sources_digest`
    (module docstring); the function must live in the ``faultgen`` package.
    Eager compilation (a signature given) happens before the cache is attached,
    so such kernels are not cached.
    """
    import numba

    if args and inspect.isfunction(args[0]):  # @njit or njit(func, **options)
        return njit(*args[1:], **options)(args[0])
    cache = options.pop("cache", False)
    decorate = numba.njit(*args, **options)
    if not cache:
        return decorate

    def decorator(func):
        dispatcher = decorate(func)
        _enable_kernel_cache(dispatcher)
        return dispatcher

    return decorator
