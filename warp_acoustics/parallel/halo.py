"""The one halo exchange of the solver on several MPI ranks, for every structure and dimension.

After each half step a rank sends its peers the values their halos hold and waits for its own
halo: :class:`Halo` does this for any list of peers, each given by the local indices this rank
sends and the local indices its reply lands in (a run of consecutive indices, as the 1D slabs'
and the lattice planes' halos are, or any index set, as the CSR rows' are). Values are moved,
not computed: the arrays hold the single process's bits afterwards.

On a CPU the arrays are read and written in place through NumPy views. On a CUDA device the
exchange is staged (the MPI wheels are not CUDA-aware): a kernel gathers a peer's entries of
the half step's arrays into one device buffer (vector arrays' components side by side), which
is copied to a pinned host buffer; after the device is synchronised the host buffers go to
MPI; what arrives is copied to a device buffer and a kernel scatters it into the halo's entries.

Two entries may name the same peer (a periodic set of two slabs has the same rank on both
sides): each entry then carries the tags of its two messages, so that what travels towards
one side lands in the halo of the other.
"""

from __future__ import annotations

import time
from typing import Any, Optional

import numpy as np
import warp as wp

#: the tag of an entry given without tags
TAG = 7


def _as_slice(idx: np.ndarray):
    """``idx`` as a slice where it is a run of consecutive indices (a view, no gather), else itself."""
    idx = np.asarray(idx, dtype=np.int64)
    if idx.size and np.all(np.diff(idx) == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


@wp.kernel
def _pack(src: wp.array2d(dtype=Any), rows: wp.array(dtype=wp.int32), col: int, out: wp.array2d(dtype=Any)):
    """out[k, col + c] = src[rows[k], c]: a peer's entries of one array, its components at column ``col``."""
    k, c = wp.tid()
    out[k, col + c] = src[rows[k], c]


@wp.kernel
def _unpack(inb: wp.array2d(dtype=Any), col: int, rows: wp.array(dtype=wp.int32), dst: wp.array2d(dtype=Any)):
    """dst[rows[k], c] = inb[k, col + c]: what a peer sent, into the halo's entries of one array."""
    k, c = wp.tid()
    dst[rows[k], c] = inb[k, col + c]


_SCALARS = (wp.float16, wp.float32, wp.float64, wp.int32, wp.int64)


def _columns(a):
    """A (n, components) view of a 1D Warp array of scalars or vectors (no copy)."""
    if wp.types.type_is_vector(a.dtype):
        k = wp.types.type_size(a.dtype)
        scalar = next(t for t in _SCALARS if wp.types.types_equal(a.dtype, wp.types.vector(k, t)))
        v = a.view(scalar)
        return v if v.ndim == 2 else v.reshape((a.shape[0], k))  # a vec1's view drops its axis of one
    return a.reshape((a.shape[0], 1))


class Halo:
    """Isend/Irecv of the halo entries of a rank's arrays with each peer rank.

    ``peers``: [(peer rank, local indices this rank sends, local indices it receives)], or
    entries of five with the tags (send tag, receive tag) of the entry's two messages last;
    without them both are :data:`TAG`.
    On a CPU the arrays are read and written in place (NumPy views); ``staged`` (the default on
    a CUDA device) gathers each peer's entries into a device buffer with a kernel, copies it to a
    host buffer (pinned on a GPU), and back and scattered on arrival.
    """

    def __init__(self, comm, peers, device=None, staged: Optional[bool] = None):
        self.comm = comm
        self.device = wp.get_device(device if device is not None else "cpu")
        self.staged = self.device.is_cuda if staged is None else bool(staged)
        # [(peer rank, local indices I send, local indices I receive, count received, send tag, receive tag)];
        # a run of consecutive indices as a slice (a view, no gather) on the host path, device index arrays staged
        self.peers = []
        for entry in peers:
            peer, send, recv = entry[:3]
            send_tag, recv_tag = (entry[3], entry[4]) if len(entry) == 5 else (TAG, TAG)
            if self.staged:
                send = wp.array(np.asarray(send, dtype=np.int32), dtype=wp.int32, device=self.device)
                recv_at = wp.array(np.asarray(recv, dtype=np.int32), dtype=wp.int32, device=self.device)
            else:
                send, recv_at = _as_slice(send), _as_slice(recv)
            self.peers.append((int(peer), send, recv_at, len(recv), int(send_tag), int(recv_tag)))
        self.seconds = 0.0  # in the exchange: copies in and out, and the wait for the peers
        self.wait_seconds = 0.0  # of which in the wait
        self.stage_seconds = 0.0  # of which, staged, in the device's packing, copies and unpacking
        self._views, self._buffers = {}, {}

    def _host(self, a):
        key = a.ptr
        if key not in self._views:
            v = a.numpy()
            self._views[key] = v.reshape(v.shape[0], -1)
        return self._views[key]

    def __call__(self, *arrays) -> None:
        from mpi4py import MPI

        if self.staged:
            return self._staged(arrays)
        t0 = time.perf_counter()
        views = [self._host(a) for a in arrays]
        requests, landing = [], []
        for peer, send, recv, k, _, recv_tag in self.peers:
            inb = np.empty((k, sum(v.shape[1] for v in views)), dtype=views[0].dtype)
            requests.append(self.comm.Irecv(inb, source=peer, tag=recv_tag))
            landing.append((inb, recv))
        for peer, send, recv, k, send_tag, _ in self.peers:
            out = np.concatenate([v[send] for v in views], axis=1) if len(views) > 1 else views[0][send]
            requests.append(self.comm.Isend(np.ascontiguousarray(out), dest=peer, tag=send_tag))
        t1 = time.perf_counter()
        MPI.Request.Waitall(requests)
        self.wait_seconds += time.perf_counter() - t1
        for inb, recv in landing:
            c = 0
            for v in views:
                v[recv] = inb[:, c:c + v.shape[1]]
                c += v.shape[1]
        self.seconds += time.perf_counter() - t0

    def _buffers_for(self, entry, rows, width, dtype):
        """(device buffer, host buffer, its NumPy view) of ``rows`` x ``width``, kept per entry and shape."""
        key = (entry, rows, width, dtype)
        if key not in self._buffers:
            dev = wp.empty((max(rows, 1), width), dtype=dtype, device=self.device)
            host = wp.empty((max(rows, 1), width), dtype=dtype, device="cpu", pinned=self.device.is_cuda)
            self._buffers[key] = (dev, host, host.numpy()[:rows])
        return self._buffers[key]

    def _staged(self, arrays) -> None:
        from mpi4py import MPI

        t0 = time.perf_counter()
        cols = [_columns(a) for a in arrays]
        widths = [c.shape[1] for c in cols]
        starts = np.cumsum([0] + widths[:-1]).tolist()  # each array's first column in a peer's buffer
        width, dtype = sum(widths), cols[0].dtype
        landing, outgoing = [], []
        for e, (peer, send, recv, k, send_tag, recv_tag) in enumerate(self.peers):
            out_dev, out_host, out_np = self._buffers_for((e, "send"), send.shape[0], width, dtype)
            if send.shape[0]:
                for c, col in zip(cols, starts):
                    wp.launch(_pack, (send.shape[0], c.shape[1]), inputs=[c, send, col], outputs=[out_dev],
                              device=self.device)
                wp.copy(out_host, out_dev)
            outgoing.append((peer, out_np, send_tag))
            landing.append((peer, recv, k, recv_tag, self._buffers_for((e, "recv"), k, width, dtype)))
        wp.synchronize_device(self.device)  # the host buffers hold what goes out; the last unpack is done
        t1 = time.perf_counter()
        requests = [self.comm.Irecv(in_np, source=peer, tag=tag) for peer, _, _, tag, (_, _, in_np) in landing]
        requests += [self.comm.Isend(out_np, dest=peer, tag=tag) for peer, out_np, tag in outgoing]
        MPI.Request.Waitall(requests)
        t2 = time.perf_counter()
        for _, recv, k, _, (in_dev, in_host, _) in landing:
            if k:
                wp.copy(in_dev, in_host)
                for c, col in zip(cols, starts):
                    wp.launch(_unpack, (k, c.shape[1]), inputs=[in_dev, col, recv], outputs=[c], device=self.device)
        wp.synchronize_device(self.device)
        t3 = time.perf_counter()
        self.wait_seconds += t2 - t1
        self.stage_seconds += (t1 - t0) + (t3 - t2)
        self.seconds += t3 - t0
