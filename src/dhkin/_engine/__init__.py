"""The kinematics engine: generated structure-of-arrays programs and their runtime (private).

The public modules (:mod:`dhkin.dh`, :mod:`dhkin.jacobian`, :mod:`dhkin.ik`) stand on this
package; it imports none of them (only :mod:`dhkin._checks` and :mod:`dhkin.errors`, two leaf
modules). It knows a robot only as a :class:`~dhkin._engine.chain.Chain`: the five D-H columns,
the joint types, and the base and tool.

**What is generated.** For each robot, straight-line Python over torch tensors that runs the D-H
recursion in *structure-of-arrays* form: the frame's rotation columns ``x, y, z`` and origin
``p`` are ``(3, B)`` tensors with the batch as the contiguous axis, so every step is one
vectorised elementwise kernel over the whole batch. Constant parameters are folded while the
code is written (a column carries a Python scale, so ``alpha = ±pi/2`` or ``a = 0`` costs no
kernel at run time); tensor parameters (calibration, randomisation, anything with grad or batch
dimensions) enter as arguments, so gradients reach them. The generators:

- :mod:`.soa`: FK (the tool pose, or every link frame for ``fk_all``), and the shared recursion
  emitter (:func:`~dhkin._engine.soa.recurse`) that every other generator reuses;
- :mod:`.soa_jac`: the geometric Jacobian, world and tool frame, also in batch-last layout for
  numeric IK's inner loop and fused with the pose;
- :mod:`.soa_vjp`: FK's vector-Jacobian product (the backward pass), and an FK that keeps the
  columns that backward reads;
- :mod:`.soa_res`: a fused FK residual test that validates closed-form IK branches;
- :mod:`.soa_scalar`: the same recursion on Python floats for one configuration on the CPU
  (FK, ``fk_all``, the Jacobian and FK's two autograd halves), where the number of tensor
  operations, not arithmetic, is the cost.

**When, and for which robots.** :class:`~dhkin._engine.chain.Chain` (built once per
:class:`dhkin.DHRobot`) generates the FK programs eagerly, because ``torch.compile`` cannot trace
``exec``; the others on first use. Every robot gets the tensor programs. Robots with constant
parameters, base and tool (``Chain.constant``) also get the Python-float programs, the saving
forward / generated backward, the residual test, and a matrix path for at most ``SMALL_BATCH``
configurations (each link affine in ``cos q, sin q, q``; few kernels). The closed-form backward
(:mod:`.autograd`) is a custom autograd Function for those robots; robots with tensor
parameters differentiate through the generated tensor code itself.

**What is cached.** Programs are memoised per chain, and globally by *structure* (the table's
floats, the names of its tensor parameters, the base and tool entries) in a bounded table
(:func:`~dhkin._engine.soa.cached`, 512 entries, oldest dropped): ``robot.replace(d=tensor)``
in a calibration loop reuses the same code. Constants per dtype and device (base columns, the
affine link terms) are cached on the chain.

**Large batches.** Without grad, batches above ``CHUNK`` run in cache-sized chunks written into
one output; :mod:`.parallel` runs independent blocks of a batch on worker threads with one
intra-op thread each (closed-form IK).
"""
