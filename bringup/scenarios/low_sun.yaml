# Low sun: dark, low-contrast terrain with long shadows (fewer, weaker features).
scene: {sun_elevation_deg: 8}
