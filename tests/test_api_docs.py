"""The API docs page works offline: its script and style come from the studio, not a CDN."""

import re

import httpx
import pytest

from studio.api.app import create_app
from studio.api.security import Settings


@pytest.fixture
def client(tmp_path):
    app = create_app(Settings(port=0, sessions=tmp_path), recording=False)
    transport = httpx.ASGITransport(app=app)
    return httpx.AsyncClient(transport=transport, base_url="http://127.0.0.1")


@pytest.mark.anyio
async def test_docs_page_loads_only_local_assets(client) -> None:
    async with client:
        page = await client.get("/docs")
        assert page.status_code == 200
        urls = re.findall(r"""(?:src|href|url)\s*[:=]\s*['"]([^'"]+)['"]""", page.text)
        assert urls, page.text
        assert not [u for u in urls if u.startswith(("http:", "https:", "//"))], urls
        for asset in ("/docs-assets/swagger-ui-bundle.js", "/docs-assets/swagger-ui.css"):
            response = await client.get(asset)
            assert response.status_code == 200 and len(response.content) > 10_000, asset
        assert "validatorUrl" in page.text


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"
