"""The trained model of a session."""

from typing import Any

from fastapi import APIRouter

from studio.api.deps import SessionDep
from studio.api.schemas import ModelIn, ModelPublic
from studio.api.teaching_schemas import ModelUpdate
from studio.exceptions import NotFound

router = APIRouter(prefix="/sessions/{session_id}/model", tags=["model"])


@router.post("", response_model=ModelPublic, status_code=201)
def train(body: ModelIn, session: SessionDep) -> dict[str, Any]:
    """Encode the demonstrations per frame (GMM, BIC) and weight the frames (K, BIC, weights)."""
    return session.train(body.components, body.frames, body.alphas, body.seed)


@router.get("", response_model=ModelPublic)
def read_model(session: SessionDep) -> dict[str, Any]:
    """The trained model's summary (404 before training)."""
    if session.model_info is None:
        raise NotFound(f"session {session.id} has no trained model yet")
    return session.model_info


@router.patch("", response_model=ModelPublic)
def reweight(body: ModelUpdate, session: SessionDep) -> dict[str, Any]:
    """Re-weight the trained model's frames by new alphas (3.29) without retraining: "gamma-ik" and
    "constraint-ik" reproduce with them at once; "ds", "potential-field" and "learned-ds" ignore them."""
    return session.set_alphas(body.alphas)
