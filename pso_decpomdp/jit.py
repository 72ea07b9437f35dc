"""Shared numba helpers of the compiled kernels: compile options and intrinsics.

Every kernel (navigation rollouts, controller values) compiles with the same options,
so a change of policy (caching, the error model, fastmath) is made once, here.
"""

from __future__ import annotations

from numba import types
from numba.extending import intrinsic

# "contract" lets LLVM fuse a * b + c into one FMA (the polynomials' cost halves);
# the blocked-move test is compiled without it, so its orientation signs are
# computed exactly as geometry.segments_touch computes them.
JIT = {"cache": True, "error_model": "numpy", "fastmath": {"contract"}}
JIT_EXACT = {"cache": True, "error_model": "numpy", "fastmath": False}


@intrinsic
def wide_vectors(typingctx):
    """Ask LLVM for 512-bit vectors in the calling function (where AVX-512 exists).

    LLVM's default tuning for recent Intel cores prefers 256-bit vectors; the string
    attribute "prefer-vector-width" overrides it per function. llvmlite's attribute
    set checks names against a list of flag attributes, so the key-value string is
    added to the underlying set directly. On CPUs without AVX-512 it has no effect.
    """

    def codegen(context, builder, signature, args):
        try:
            set.add(builder.function.attributes, '"prefer-vector-width"="512"')
        except TypeError:  # llvmlite changed its attribute set: keep LLVM's default
            pass
        return context.get_dummy_value()

    return types.none(), codegen
