"""ARA perception: the switching control's surface assessment (plane, area, height)."""
