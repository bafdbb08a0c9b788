"""The trained model of a session."""

from typing import Any

from fastapi import APIRouter, Query, Request

from studio.api.commands import run_command
from studio.api.deps import SessionDep
from studio.api.schemas import ModelIn, ModelPublic
from studio.api.teaching_schemas import ModelParametersPublic, ModelUpdate
from studio.exceptions import NotFound
from studio.learn.task_model import TaskModel

router = APIRouter(prefix="/sessions/{session_id}/model", tags=["model"])


@router.post("", response_model=ModelPublic, status_code=201)
async def train(body: ModelIn, session: SessionDep, request: Request) -> dict[str, Any]:
    """Encode the demonstrations per frame (GMM, BIC) and weight the frames (K, BIC, weights)."""
    args = (body.components, body.frames, body.alphas, body.seed)
    return await run_command(request, session, session.train, *args)


def model_parameters(model: TaskModel) -> dict[str, dict[str, Any]]:
    """Each frame's GMM on [t, xi] (priors, means, covariances of (3.18)-(3.19); and the latent space
    (3.48) its coordinates live in, if any), and the hand command's GMM on [t, h] as "gripper"."""
    gmms = {**model.gmms, **({"gripper": model.gripper_gmm} if model.gripper_gmm is not None else {})}
    out = {}
    for name, gmm in gmms.items():
        space = model.spaces.get(name)
        D = gmm.means_.shape[1]
        coordinates = "h" if name == "gripper" else ("zeta" if space is not None else "xi")
        out[name] = {
            "variables": ["t", *(f"{coordinates}{i}" for i in range(D - 1))],
            "priors": gmm.priors_.tolist(),
            "means": gmm.means_.tolist(),
            "covariances": gmm.covariances_.tolist(),
            "latent_mean": None if space is None else space.mean_.tolist(),
            "latent_components": None if space is None else space.components_.tolist(),
        }
    return out


@router.get("", response_model=ModelParametersPublic)
def read_model(
    session: SessionDep,
    parameters: bool = Query(False, description="add each frame's GMM: priors, means, covariances"),
) -> dict[str, Any]:
    """The trained model's summary (404 before training), with its parameters on request."""
    model, info = session.model, session.model_info
    if model is None or info is None:
        raise NotFound(f"session {session.id} has no trained model yet")
    return {**info, "parameters": model_parameters(model) if parameters else None}


@router.patch("", response_model=ModelPublic)
def reweight(body: ModelUpdate, session: SessionDep) -> dict[str, Any]:
    """Re-weight the trained model's frames by new alphas (3.29) without retraining: "gamma-ik" and
    "constraint-ik" reproduce with them at once; "ds", "potential-field" and "learned-ds" ignore them."""
    return session.set_alphas(body.alphas)
