/* shinymetal.sl - metal surface plus a mirror reflection looked up in an
 * environment map (world-space reflection direction). With no map given it
 * shades like metal. Written from RISpec 3.2 Appendix A (A.2, "Shiny metal").
 */

surface
shinymetal(
    float Ka = 1;
    float Ks = 1;
    float Kr = 1;
    float roughness = .1;
    string texturename = "")
{
    normal Nf = faceforward(normalize(N), I);
    vector V = -normalize(I);
    vector D = reflect(I, normalize(Nf));
    color Cr = 0;

    D = vtransform("current", "world", D);
    if (texturename != "")
        Cr = Kr * color environment(texturename, D);

    Oi = Os;
    Ci = Os * Cs * (Ka * ambient() + Ks * specular(Nf, V, roughness) + Cr);
}
